#!/usr/bin/env bash
# Main job: builds both FMUs and runs a formation co-simulation through FMI with the Rust master.
# Extra arguments go to the master (e.g. --scenario scenarios/<name>.toml).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release -q -p fmu_build
cargo run --profile dist -q -p lorentz_master --bin lorentz-formation -- "$@"
