#!/usr/bin/env bash
# 10,000-scenario sweeps with features, end to end (simulate, G-Link-200 sensor model, blind
# analysis, channel and record-level feature rows, Parquet), on all cores: the lab sweep (the
# paper's beam) and the field sweep (pipelines/field-sweep.toml), each timed, and their ratio.
# Run from the repository root: bash benches/sweep.sh [N]
set -euo pipefail
n="${1:-10000}"
cargo build --release -q -p spanlab-cli
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
bin="${CARGO_TARGET_DIR:-target}/release/spanlab"
run() { # name, extra args...
    local name=$1
    shift
    local start end
    start=$(date +%s.%N)
    "$bin" sweep --out "$out/$name" --n "$n" --seed 1 --json -q "$@" > "$out/$name.json"
    end=$(date +%s.%N)
    echo "$name $start $end"
}
{
    run lab
    run field --spec pipelines/field-sweep.toml
} > "$out/times"
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
walls = {}
for line in open(out + "/times"):
    name, start, end = line.split()
    s = json.load(open(f"{out}/{name}.json"))
    walls[name] = float(end) - float(start)
    print(f"{name:>5}: {s['scenarios']} scenarios, {s['rows']} channel rows and "
          f"{s['scenarios']} record rows in {walls[name]:.1f} s wall "
          f"({s['scenarios'] / walls[name]:.0f} scenarios/s)")
print(f"field / lab wall time: {walls['field'] / walls['lab']:.2f}")
PY
