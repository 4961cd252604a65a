#!/usr/bin/env bash
# The allantools agreement check: our `odocab allan` and allantools' oadev (PyPI) on the
# same static recordings and τ must agree within 1e-6 relative at every τ (the same
# estimator). Makes a venv with allantools and numpy under target/ (or $ALLANTOOLS_VENV),
# then checks two files: a simulated gyro's volts (`odocab bench-data static`) and a
# numpy-generated rate file. Exit status 0 when they agree.
#
#   bash scripts/allantools/check.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="${ALLANTOOLS_VENV:-$target/allantools-venv}"
work="$(mktemp -d "${TMPDIR:-/tmp}/odocab-allantools.XXXXXX")"
trap 'rm -rf "$work"' EXIT

# Made again when its pip cannot run (a venv moved or half made: its scripts' #! lines
# name the old place).
if ! "$venv/bin/pip" --version >/dev/null 2>&1; then
    python3 -m venv --clear "$venv"
fi
# Pinned: the versions this check was written against.
"$venv/bin/pip" install --quiet --disable-pip-version-check allantools==2024.6 numpy==2.4.6 scipy==1.17.1
py="$venv/bin/python"

cd "$root"
cargo build --quiet -p odocab
odocab="$target/debug/odocab"

status=0
# 1. A simulated gyro unit's voltage at rest, 6 minutes at 500 Hz.
"$odocab" bench-data static --hours 0.1 --out "$work/volts.csv"
"$odocab" allan "$work/volts.csv" --json > "$work/volts.json"
"$py" "$here/compare.py" "$work/volts.csv" "$work/volts.json" || status=1
# 2. Rates: white noise and a rate random walk, 10 minutes at 200 Hz.
"$py" "$here/make_static.py" "$work/rates.csv"
"$odocab" allan "$work/rates.csv" --json > "$work/rates.json"
"$py" "$here/compare.py" "$work/rates.csv" "$work/rates.json" || status=1
exit $status
