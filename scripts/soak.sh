#!/usr/bin/env bash
# The soak (issue 25): `odocab sim` recording, 100 viewers and a driver that drives,
# e-stops and resets, releases and takes control, for SECONDS (default 3600) after a
# minute of warm-up; the sim's RSS, threads and file descriptors sampled every 10 s;
# at the end the sim is stopped and its recording checked and replayed. Prints PASS or
# FAIL per target (docs/testing.md, "The soak") and exits 1 on a FAIL.
#
#   scripts/soak.sh [SECONDS] [VIEWERS] [more arguments for the load example, e.g. --json]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/toolchain.sh
seconds=${1:-3600}
viewers=${2:-100}
shift 2 || shift $# || true

# Build first, so the compiler is not part of the load measured. `--bin odocab` too:
# with `--example` alone cargo builds only the example, and the sim would be stale.
cargo build --release --quiet -p odocab -p odocab-server --bin odocab --example load
bin=${CARGO_TARGET_DIR:-target}/release
dir=$(mktemp -d)
token=$(od -An -N16 -tx1 /dev/urandom | tr -d ' \n')
"$bin/odocab" sim --record "$dir/soak.mcap" --bind 127.0.0.1:0 --token "$token" \
    >"$dir/sim.out" 2>"$dir/sim.err" &
sim=$!
# Only the sim started here is ended, by its own pid.
trap 'kill "$sim" 2>/dev/null || true; wait "$sim" 2>/dev/null || true; rm -rf "$dir"' EXIT
trap 'exit 130' INT TERM
for _ in $(seq 100); do
    grep -q '^dashboard: ' "$dir/sim.out" 2>/dev/null && break
    sleep 0.1
done
addr=$(sed -n 's|^dashboard: http://\(.*\)/$|\1|p' "$dir/sim.out")
[ -n "$addr" ] || { cat "$dir/sim.err" >&2; echo "error: odocab sim did not start" >&2; exit 2; }
echo "soak: odocab sim pid $sim on $addr, recording to $dir/soak.mcap; load now: $(uptime)" >&2
status=0
"$bin/examples/load" --url "$addr" --token "$token" --pid "$sim" \
    --recording "$dir/soak.mcap" --viewers "$viewers" --seconds "$seconds" --warmup 60 \
    --progress "$@" || status=$?
wait "$sim" || true
cat "$dir/sim.err" >&2
echo "soak: load at the end: $(uptime)" >&2
exit "$status"
