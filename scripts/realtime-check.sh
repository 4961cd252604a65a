#!/usr/bin/env bash
# The periodic executor's real-time check (issue 10): 500 Hz for SECONDS (default 600)
# with the other core kept busy, then a plain thread::sleep loop for as long, in the
# same run; prints both results (docs/runtime.md, "How to measure").
#
#   scripts/realtime-check.sh [SECONDS] [more arguments for the jitter example, e.g. --json]
#
# Run as root (or with CAP_SYS_NICE and CAP_IPC_LOCK) for SCHED_FIFO and locked memory;
# without them it still runs, and says what it was refused.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/toolchain.sh
seconds=${1:-600}
shift || true

# Build first, so the compiler is not part of the load being measured.
cargo build --release --quiet -p odocab-runtime --example jitter
bin=target/release/examples/jitter

# The load: a shell busy loop on the last CPU, the measurement on CPU 0 ("the other
# core busy"). Without taskset or with one CPU, the load is left to the scheduler.
ncpu=$(nproc)
pin=()
if command -v taskset >/dev/null 2>&1 && [ "$ncpu" -ge 2 ]; then
    taskset -c "$((ncpu - 1))" bash -c 'while :; do :; done' &
    pin=(taskset -c 0)
    where="CPU $((ncpu - 1)), measuring on CPU 0"
else
    bash -c 'while :; do :; done' &
    where="any CPU (no taskset or a single CPU)"
fi
load_pid=$!
# Only the loop started here is ended, by its own pid.
trap 'kill "$load_pid" 2>/dev/null || true; wait "$load_pid" 2>/dev/null || true' EXIT
trap 'exit 130' INT TERM
echo "load: busy loop pid $load_pid on $where; ${seconds} s per loop, $((2 * seconds)) s in all" >&2
# The kernel's preemption decides how long a non-preemptible kernel path of another
# process can hold back a real-time wake-up: "none" allows milliseconds, PREEMPT_RT
# tens of microseconds.
preempt=$(cat /sys/kernel/debug/sched/preempt 2>/dev/null \
    || dmesg 2>/dev/null | grep -o 'Dynamic Preempt: .*' | tail -n 1 \
    || true)
[ -e /sys/kernel/realtime ] && preempt="PREEMPT_RT"
echo "kernel: $(uname -r); ${preempt:-preemption mode unknown}; $ncpu CPUs; load average $(cut -d' ' -f1-3 /proc/loadavg)" >&2

"${pin[@]}" "$bin" --seconds "$seconds" "$@"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
