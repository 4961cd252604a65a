#!/usr/bin/env bash
# Runs every fuzz target (or those named) for SECONDS each (default 300), with the
# allocation bounds of docs/testing.md, "Fuzzing". New inputs go to fuzz/work/TARGET
# (not committed); crashes to fuzz/artifacts/TARGET. Stable Rust, no sanitizer, unless
# FUZZ_SANITIZER=address (nightly: one malloc over -malloc_limit_mb is then a crash).
# FUZZ_TIMEOUT: libFuzzer's per-input timeout, wall-clock seconds (default 30).
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:-300}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(csv_mapping mcap vehicle_toml sim_toml calibration_toml mapping_toml procedure_toml client_message candump dbc_decode)
sanitizer=${FUZZ_SANITIZER:-none}
toolchain=+stable
[ "$sanitizer" = none ] || toolchain=+nightly
for t in "${targets[@]}"; do
    mkdir -p "work/$t"
    cargo $toolchain fuzz run -s "$sanitizer" "$t" "work/$t" "corpus/$t" -- \
        -max_total_time="$seconds" -rss_limit_mb=2560 -malloc_limit_mb=1100 -timeout=${FUZZ_TIMEOUT:-30} \
        -print_final_stats=1 2>&1 | tee "work/$t.log" | grep -E "^#|==|panicked|ERROR|stat::" || true
done
