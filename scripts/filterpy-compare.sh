#!/usr/bin/env bash
# Runs odocab's `ekf` filter model in Rust and in FilterPy on the same input, in the same
# run, and prints steps per second for both and their ratio.
#
#   scripts/filterpy-compare.sh [MINUTES]      (default 2 minutes of 500 Hz frames)
#
# Creates a virtual environment under target/filterpy-venv (pip install filterpy==1.4.5
# numpy from PyPI, once), writes the input with the `filterpy_input` example
# (crates/filter/examples/filterpy_input.rs) and runs scripts/filterpy_ekf.py on it. The
# Rust figure covers the whole estimator on the raw frames (encoder unwrapping and the
# least-squares odometry included); FilterPy is handed those precomputed, so the ratio
# flatters FilterPy slightly. Both print their final state, which should agree.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes="${1:-2}"
venv=target/filterpy-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet filterpy==1.4.5 numpy
fi
mkdir -p target/filterpy
cargo build --quiet --release -p odocab-filter --example filterpy_input
rust_out=$(./target/release/examples/filterpy_input target/filterpy/frames.csv "$minutes")
py_out=$("$venv/bin/python" scripts/filterpy_ekf.py target/filterpy/frames.csv)
echo "$rust_out"
echo "$py_out"
rust=$(echo "$rust_out" | awk '/^rust_steps_per_s/ {print $2}')
py=$(echo "$py_out" | awk '/^filterpy_steps_per_s/ {print $2}')
awk -v r="$rust" -v p="$py" 'BEGIN { printf "ratio rust/filterpy %.0f\n", r / p }'
