#!/usr/bin/env bash
# Every test: set up, rustfmt/clippy, synthesize the default controller once (shared by the
# tests through HYPERLPV_CONTROLLER), the Rust tests of the whole workspace (release build:
# synthesis and mu sweeps are slow unoptimized), the FMU, valgrind memcheck of the FMU boundary
# (short version; `scripts/memcheck.sh --full` for the long one), then the Python tests in
# tests/ (FMPy, and fmi-sim as a second host).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export OPENBLAS_NUM_THREADS=1
cargo fmt --all -- --check
cargo clippy --locked --workspace --all-targets -- -D warnings
mkdir -p target
target/release/hyperlpv synth --out target/controller.json
export HYPERLPV_CONTROLLER="$PWD/target/controller.json"
cargo test --locked --workspace --release
target/release/hyperlpv fmu --controller target/controller.json
scripts/memcheck.sh
.venv/bin/python -m pytest -q tests
