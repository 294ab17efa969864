#!/usr/bin/env bash
# Regenerates docs/PERFORMANCE.md (benchmarks: about 15 minutes on 2 cores; run on a quiet machine).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release -q -p fmu_build
cargo build --profile dist -q -p lorentz_master --bin lorentz-formation
.venv/bin/python scripts/performance.py "$@"
