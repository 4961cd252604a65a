#!/usr/bin/env bash
# Seeds fuzz/corpus/TARGET/ from the project's test fixtures and shipped files
# (docs/testing.md, "Fuzzing"). The result is committed; run again after a fixture is
# added. A csv_mapping seed is the mapping's TOML, a NUL byte, the CSV.
set -euo pipefail
cd "$(dirname "$0")/.."
c=fuzz/corpus
mkdir -p $c/{csv_mapping,mcap,vehicle_toml,sim_toml,calibration_toml,mapping_toml,procedure_toml,client_message,candump,dbc_decode}
data=crates/log/tests/data
for m in $data/*.toml; do
    name=$(basename "$m" .toml)
    cp "$m" "$c/mapping_toml/seed-$name.toml"
    if [ -f "$data/$name.csv" ]; then
        { cat "$m"; printf '\0'; cat "$data/$name.csv"; } > "$c/csv_mapping/seed-$name"
    fi
done
for m in data/real/*/mapping.toml; do
    cp "$m" "$c/mapping_toml/seed-real-$(basename "$(dirname "$m")").toml"
done
for csv in $data/*.csv; do  # the native columns, no mapping
    cp "$csv" "$c/csv_mapping/seed-native-$(basename "$csv" .csv)"
done
# CAN: the candump fixtures; each DBC, a NUL byte, then a fixture's first frames' bytes.
for log in $data/can/*.log; do
    cp "$log" "$c/candump/seed-$(basename "$log" .log)"
done
for dbc in $data/can/*.dbc config/can/*.dbc; do
    name=$(basename "$dbc" .dbc)
    { cat "$dbc"; printf '\0'; printf '\x10\x27\x0f\x7f\x0a\x5b\x00\x00\x01\x64\x00\x3c\xfe\xdc\xba\x98'; } > "$c/dbc_decode/seed-$name"
done
cp config/can/sim.toml "$c/mapping_toml/seed-can-sim.toml"
for v in config/cycab.toml config/car.toml config/tricycle.toml data/real/*/vehicle.toml; do
    cp "$v" "$c/vehicle_toml/seed-$(echo "$v" | tr / -)"
done
cp config/sim.toml $c/sim_toml/seed-sim.toml
printf '[seed]\n' > $c/sim_toml/seed-empty-section.toml
# The calibration file documented in docs/formats.md, section by section and whole.
awk '/^## Calibration files/ { on = 1 } on && /^```toml/ { keep = 1; next }
     keep && /^```/ { exit } keep' docs/formats.md > $c/calibration_toml/seed-formats.toml
printf '[gyro]\nzero_rate_v = 2.5\n' > $c/calibration_toml/seed-gyro.toml
for p in crates/runtime/procedures/*.toml config/procedures/*.toml; do
    cp "$p" "$c/procedure_toml/seed-$(basename "$p")"
done
i=0
while IFS= read -r line; do
    i=$((i + 1))
    printf '%s' "$line" > "$c/client_message/seed-$i.json"
done <<'MESSAGES'
{"type":"take_control","token":"0123abcd"}
{"type":"release_control"}
{"type":"drive","seq":3,"speed":0.5,"steer":-0.1}
{"type":"drive","seq":4,"speed":1,"steer":0,"t_ms":1234.5}
{"type":"estop"}
{"type":"reset","token":"0123abcd"}
{"type":"procedure","name":"circles50"}
{"type":"stop"}
MESSAGES
CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target} cargo run -q -p odocab-fuzz --example seed_recording -- $c/mcap/seed-200.mcap 200
CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target} cargo run -q -p odocab-fuzz --example seed_recording -- $c/mcap/seed-1200.mcap 1200
head -c 4000 $c/mcap/seed-1200.mcap > $c/mcap/seed-1200-cut.mcap  # a recording cut short
