#!/usr/bin/env bash
# The `estimate` target: one hour of 500 Hz frames, `odocab.estimate` called from Python
# against `odocab replay` on the same recording, in the same run, both release builds.
# Prints the median wall times over REPEATS alternated pairs and the median ratio
# Python / replay. Not a test: speed is measured, never asserted.
#
#   bash scripts/python/estimate-speed.sh [ESTIMATOR] [REPEATS]     (ekf, 5)
#
# The release wheel is built into the venv of scripts/python/check.sh with `maturin
# develop --release` (a few minutes the first time). The recording is `odocab sim
# --headless --lockstep` for 3600 s: the Cycab driven by config/procedures/hour.toml
# (`mixed` twenty times; $PROCEDURE for another); replay runs only ESTIMATOR
# (`--estimator`), and the Python side times read_recording + estimate, what replay
# does (replay also builds its report).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="${ODOCAB_PY_VENV:-$target/evo-venv}"
estimator="${1:-ekf}"
repeats="${2:-5}"
work="$(mktemp -d "${TMPDIR:-/tmp}/odocab-speed.XXXXXX")"
trap 'rm -rf "$work"' EXIT

[ -x "$venv/bin/maturin" ] || { echo "run scripts/python/check.sh first (it makes $venv)" >&2; exit 2; }
cd "$root"
cargo build --quiet --release -p odocab
VIRTUAL_ENV="$venv" "$venv/bin/maturin" develop --quiet --release \
    --manifest-path python/Cargo.toml >&2
odocab="$target/release/odocab"
"$odocab" sim --headless --lockstep --procedure "${PROCEDURE:-config/procedures/hour.toml}" --duration 3600 \
    --record "$work/hour.mcap" --json > /dev/null

# Alternated, replay then Python, so that a loaded machine weighs on both alike; the
# medians and the median of the pairs' ratios.
: > "$work/times"
for _ in $(seq "$repeats"); do
    s=$(date +%s.%N)
    "$odocab" replay "$work/hour.mcap" --estimator "$estimator" --json > /dev/null
    e=$(date +%s.%N)
    py=$("$venv/bin/python" - "$work/hour.mcap" "$estimator" <<'PY'
import sys, time
import odocab
s = time.perf_counter()
run = odocab.read_recording(sys.argv[1])
odocab.estimate(run, sys.argv[2])
print(time.perf_counter() - s)
print(f"frames {len(run)}", file=sys.stderr)
PY
)
    echo "$(echo "$e - $s" | bc) $py" >> "$work/times"
done
awk -v n="$estimator" '
    function median(a, k,   i, j, t) {
        for (i = 1; i <= k; i++) for (j = i + 1; j <= k; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
        return (k % 2) ? a[(k + 1) / 2] : (a[k / 2] + a[k / 2 + 1]) / 2
    }
    { r[NR] = $1; p[NR] = $2; q[NR] = $2 / $1 }
    END {
        printf "odocab replay --estimator %s: median %.2f s\n", n, median(r, NR)
        printf "odocab.estimate (read_recording + estimate): median %.2f s\n", median(p, NR)
        printf "ratio python/replay: median of %d pairs %.3f\n", NR, median(q, NR)
    }' "$work/times"
