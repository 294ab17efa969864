#!/usr/bin/env bash
# Builds the Python wheel of python/ (lorentz_formation) into target/wheels and prints its path:
# 1. the FMI 2.0 FMUs (`cargo run --release -q -p fmu_build`, into a private folder so that a
#    concurrent build cannot swap them midway),
# 2. copies them and scenarios/*.toml into python/src/lorentz_formation/{fmus,scenarios}/ (the
#    package data; git-ignored copies),
# 3. `maturin build --release`: the master binary lorentz-formation (master/Cargo.toml, maturin's
#    bin bindings) as the wheel's script, beside the Python package.
# Needs cargo, libclang (bindgen, for the master) and maturin ($MATURIN, else .venv/bin/maturin,
# else on PATH); the installed wheel needs none of them.
#
# Usage: scripts/build_wheel.sh [--manylinux2014]
#   default          the binary linked against this machine's glibc (wheel tag manylinux_2_<this>)
#   --manylinux2014  the binary linked by zig against glibc 2.17 like the FMUs (maturin --zig; needs
#                    ziglang, in .venv from scripts/setup.sh): a wheel for older Linux too, at the
#                    cost of a second build of the dependencies for the explicit target (minutes)
set -euo pipefail
portable=()
case "${1:-}" in
  "") ;;
  --manylinux2014) portable=(--zig --compatibility manylinux_2_17) ;;
  *) echo "build_wheel.sh: unknown argument $1 (use --manylinux2014 or nothing)" >&2; exit 2 ;;
esac
cd "$(dirname "$0")/.."
root=$(pwd)
maturin=${MATURIN:-}
if [ -z "$maturin" ]; then
  if [ -x .venv/bin/maturin ]; then maturin=$root/.venv/bin/maturin
  elif command -v maturin >/dev/null; then maturin=$(command -v maturin)
  else echo "build_wheel.sh: maturin not found (scripts/setup.sh installs it into .venv, or set MATURIN)" >&2; exit 1
  fi
fi
[ -f master/Cargo.toml ] || { echo "build_wheel.sh: master/Cargo.toml missing (the lorentz-formation binary's crate)" >&2; exit 1; }
fmus=$(mktemp -d)
trap 'rm -rf "$fmus"' EXIT
cargo run --release -q -p fmu_build -- --out "$fmus" >&2
pkg=python/src/lorentz_formation
rm -rf "$pkg/fmus" "$pkg/scenarios"
mkdir -p "$pkg/fmus" "$pkg/scenarios"
cp "$fmus/fmi2/FormationPlant.fmu" "$fmus/fmi2/HybridLqrController.fmu" "$pkg/fmus/"
cp scenarios/*.toml "$pkg/scenarios/"
wheels="$root/target/wheels"
mkdir -p "$wheels"
rm -f "$wheels"/lorentz_formation-*.whl
# maturin --zig runs `python -m ziglang`: the venv's python with ziglang first on PATH.
(cd python && PATH="$root/.venv/bin:$PATH" "$maturin" build --release ${portable[@]+"${portable[@]}"} --out "$wheels" >&2)
wheel=$(ls "$wheels"/lorentz_formation-*.whl 2>/dev/null | head -1)
[ -n "$wheel" ] || { echo "build_wheel.sh: maturin built no wheel" >&2; exit 1; }
echo "$wheel"
