#!/usr/bin/env bash
# Every test: set up, then the Rust tests (unit + integration, whole workspace), lints, and
# the Python/FMPy tests in tests/ with the project venv.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export OPENBLAS_NUM_THREADS=1
cargo fmt --all -- --check
cargo clippy --locked --workspace --all-targets -- -D warnings
cargo test --locked --workspace --release
if ls tests/test_*.py >/dev/null 2>&1; then
    .venv/bin/python -m pytest -q tests
else
    echo "no Python tests yet"
fi
