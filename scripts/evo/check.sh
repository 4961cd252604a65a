#!/usr/bin/env bash
# The evo agreement check: a run recorded by `odocab sim`, replayed with its trajectories
# exported as TUM files, and for every estimator evo's APE (`evo_ape tum truth.txt
# NAME.txt --align`, evo from PyPI) against odocab's aligned ATE of the same samples:
# they must agree within 1e-6 relative (compare.py). Makes a venv with evo under target/
# (or $EVO_VENV). Exit status 0 when they agree.
#
#   bash scripts/evo/check.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="${EVO_VENV:-$target/evo-venv}"
work="$(mktemp -d "${TMPDIR:-/tmp}/odocab-evo.XXXXXX")"
trap 'rm -rf "$work"' EXIT

# Made again when its pip cannot run (a venv moved or half made: its scripts' #! lines
# name the old place).
if ! "$venv/bin/pip" --version >/dev/null 2>&1; then
    python3 -m venv --clear "$venv"
fi
# Pinned: the versions this check was written against (numpy and scipy do the fit, and
# match the allantools check's).
"$venv/bin/pip" install --quiet --disable-pip-version-check evo==1.38.1 numpy==2.4.6 scipy==1.17.1

cd "$root"
cargo build --quiet -p odocab
odocab="$target/debug/odocab"

"$odocab" sim --headless --lockstep --procedure circles50 --record "$work/run.mcap" --json > "$work/sim.json"
"$odocab" replay "$work/run.mcap" --export-tum "$work/tum" --json > "$work/replay.json"
# evo keeps its settings in ~/.evo and matplotlib its cache under ~: a home of the check's
# own, so a user's evo settings cannot change the figures and nothing is left in theirs.
mkdir -p "$venv/home"
HOME="$venv/home" MPLBACKEND=Agg \
    "$venv/bin/python" "$here/compare.py" "$venv/bin/evo_ape" "$work/tum" "$work/replay.json"
