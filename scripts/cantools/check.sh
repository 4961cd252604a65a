#!/usr/bin/env bash
# The cantools agreement check: every signal odocab decodes from the CAN fixtures'
# candump logs through their DBC files (crates/log/examples/can_decode.rs) against
# cantools' decoding of the same lines (its own candump reader and DBC parser, from
# PyPI): the same signals of the same lines, the same values (compare.py). Makes a venv
# with cantools under target/ (or $CANTOOLS_VENV). Exit status 0 when they agree.
#
#   bash scripts/cantools/check.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="${CANTOOLS_VENV:-$target/cantools-venv}"
work="$(mktemp -d "${TMPDIR:-/tmp}/odocab-cantools.XXXXXX")"
trap 'rm -rf "$work"' EXIT

# Made again when its pip cannot run (a venv moved or half made: its scripts' #! lines
# name the old place).
if ! "$venv/bin/pip" --version >/dev/null 2>&1; then
    python3 -m venv --clear "$venv"
fi
# Pinned: the version this check was written against.
"$venv/bin/pip" install --quiet --disable-pip-version-check cantools==45.1.0

cd "$root"
cargo build --quiet -p odocab-log --example can_decode
decode="$target/debug/examples/can_decode"
data=crates/log/tests/data/can
status=0
for pair in mixed.dbc:mixed.log mixed.dbc:ascii.log mixed.dbc:untimed.log \
            ../../../../../config/can/sim.dbc:run.log; do
    dbc="$data/${pair%%:*}"
    log="$data/${pair##*:}"
    "$decode" "$dbc" "$log" > "$work/odocab.tsv"
    "$venv/bin/python" "$here/compare.py" "$dbc" "$log" "$work/odocab.tsv" || status=1
done
exit $status
