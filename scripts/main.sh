#!/usr/bin/env bash
# The main job: set up, then print the default model (Table 2 check, rigid-body poles,
# generalized-plant dimensions). Later issues extend this to the FMU and the report.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export OPENBLAS_NUM_THREADS=1
cargo run --release --locked -q -- model
