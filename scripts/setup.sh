#!/usr/bin/env bash
# One-time set-up on a fresh Debian 12 (bookworm) x86-64 machine: system packages (the system
# OpenBLAS that Clarabel links), the Python venv with the pinned test dependencies, and the
# Rust build. Idempotent: re-running only does what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
# valgrind: scripts/memcheck.sh; libclang-dev: bindgen inside fmi-sim (below); binutils: objcopy
# (the FMU library stripped, its debug info kept apart) and objdump (its glibc symbol test)
for pkg in libopenblas-dev libgfortran-12-dev pkg-config fonts-dejavu-core valgrind libclang-dev binutils; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
    echo "setup: installing ${need_apt[*]}"
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}"
fi

if [ ! -x .venv/bin/python ] || ! cmp -s requirements.txt .venv/.requirements.txt; then
    echo "setup: creating .venv from requirements.txt"
    python3 -m venv .venv
    .venv/bin/pip install -q --upgrade pip
    .venv/bin/pip install -q -r requirements.txt
    cp requirements.txt .venv/.requirements.txt
    rm -f .venv/.campaign.sha256
fi

# The campaign package and its console script .venv/bin/hyperlpv-campaign (docs/campaign.md):
# a regular (not editable) install, so a venv shared by several trees runs what was
# installed; re-installed when its sources change. Dependencies come pinned from
# requirements.txt above (--no-deps), the build from the venv's setuptools + wheel.
campaign_hash=$(find python -name '*.py' -o -name '*.c' -o -name pyproject.toml | LC_ALL=C sort | xargs sha256sum | sha256sum)
if [ ! -x .venv/bin/hyperlpv-campaign ] || [ "$campaign_hash" != "$(cat .venv/.campaign.sha256 2>/dev/null)" ]; then
    echo "setup: installing python/ (hyperlpv-campaign) into .venv"
    .venv/bin/pip install -q --no-deps --no-build-isolation ./python
    rm -rf python/build python/*.egg-info
    echo "$campaign_hash" > .venv/.campaign.sha256
fi

# fmi-sim, the second, independent FMI host of tests/test_fmi_sim.py (pinned version, its own
# lock file; a debug build without debug info: it compiles in about half the time of a
# release build and runs the 10 s scenario in well under a second).
FMI_SIM_VERSION=0.7.0
# (its --version prints "fmi-sim X" with a non-zero exit status)
if ! grep -qx "Error: fmi-sim $FMI_SIM_VERSION" <<<"$(target/tools/bin/fmi-sim --version 2>&1 || true)"; then
    echo "setup: installing fmi-sim $FMI_SIM_VERSION into target/tools"
    mkdir -p target/tools
    CARGO_PROFILE_DEV_DEBUG=0 cargo install --locked --debug --force \
        --root target/tools fmi-sim --version "$FMI_SIM_VERSION"
fi

export OPENBLAS_NUM_THREADS=1
cargo build --release --locked
