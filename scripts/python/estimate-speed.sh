#!/usr/bin/env bash
# The `estimate` target: one hour of 500 Hz frames, `odocab.estimate` called from Python
# against `odocab replay` on the same recording, in the same run, both release builds.
# Prints each wall time (best of REPEATS) and the ratio Python / replay. Not a test:
# speed is measured, never asserted.
#
#   bash scripts/python/estimate-speed.sh [ESTIMATOR] [REPEATS]     (ekf, 3)
#
# The release wheel is built into the venv of scripts/python/check.sh with `maturin
# develop --release` (a few minutes the first time). The recording is `odocab sim
# --headless --lockstep` for 3600 s: the Cycab driven by its `mixed` procedure, then
# held; replay runs only ESTIMATOR (`--estimator`), and the Python side times
# read_recording + estimate, what replay does (replay also builds its report).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="${ODOCAB_PY_VENV:-$target/evo-venv}"
estimator="${1:-ekf}"
repeats="${2:-3}"
work="$(mktemp -d "${TMPDIR:-/tmp}/odocab-speed.XXXXXX")"
trap 'rm -rf "$work"' EXIT

[ -x "$venv/bin/maturin" ] || { echo "run scripts/python/check.sh first (it makes $venv)" >&2; exit 2; }
cd "$root"
cargo build --quiet --release -p odocab
VIRTUAL_ENV="$venv" "$venv/bin/maturin" develop --quiet --release \
    --manifest-path python/Cargo.toml >&2
odocab="$target/release/odocab"
"$odocab" sim --headless --lockstep --procedure "${PROCEDURE:-mixed}" --duration 3600 \
    --record "$work/hour.mcap" --json > /dev/null

best_replay=inf
for _ in $(seq "$repeats"); do
    s=$(date +%s.%N)
    "$odocab" replay "$work/hour.mcap" --estimator "$estimator" --json > /dev/null
    e=$(date +%s.%N)
    best_replay=$(awk -v b="$best_replay" -v t="$(echo "$e - $s" | bc)" 'BEGIN { print (t < b) ? t : b }')
done
best_py=$("$venv/bin/python" - "$work/hour.mcap" "$estimator" "$repeats" <<'PY'
import sys, time
import odocab
path, name, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])
best = float("inf")
for _ in range(repeats):
    s = time.perf_counter()
    run = odocab.read_recording(path)
    e = odocab.estimate(run, name)
    best = min(best, time.perf_counter() - s)
print(f"{best}")
print(f"frames {len(run)}", file=sys.stderr)
PY
)
awk -v r="$best_replay" -v p="$best_py" -v n="$estimator" 'BEGIN {
    printf "odocab replay --estimator %s: %.2f s\nodocab.estimate (read_recording + estimate): %.2f s\nratio python/replay %.3f\n", n, r, p, p / r }'
