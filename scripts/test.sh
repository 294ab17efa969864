#!/usr/bin/env bash
# The whole test suite: style gates, Rust unit and integration tests (core physics, C ABI,
# modelDescription, FMU import), then the Python tests with fmpy and the other FMI tools.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -q -- -D warnings
cargo test --workspace --release
cargo run --release -q -p fmu_build
.venv/bin/python -m pytest -q tests/python
