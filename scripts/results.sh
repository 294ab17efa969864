#!/usr/bin/env bash
# Regenerates docs/RESULTS.md, docs/RESULTS_IGRF.md and docs/figures/ from the scenario files, through the FMUs.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release -q -p fmu_build
cargo build --release -q -p lorentz_master --bin lorentz-formation --example stage_law
.venv/bin/python scripts/results.py
.venv/bin/python scripts/igrf_results.py
