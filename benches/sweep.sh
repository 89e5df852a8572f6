#!/usr/bin/env bash
# 10,000-scenario sweep with features, end to end (simulate, G-Link-200 sensor model, feature
# rows, Parquet), on all cores; prints the wall time and scenarios per second.
# Run from the repository root: bash benches/sweep.sh
set -euo pipefail
cargo build --release -q -p spanlab-cli
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
bin="${CARGO_TARGET_DIR:-target}/release/spanlab"
start=$(date +%s.%N)
"$bin" sweep --out "$out" --n 10000 --seed 1 --json -q > "$out/summary.json"
end=$(date +%s.%N)
python3 - "$out/summary.json" "$start" "$end" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
wall = float(sys.argv[3]) - float(sys.argv[2])
print(f"{s['scenarios']} scenarios, {s['rows']} feature rows in {wall:.1f} s wall "
      f"({s['scenarios'] / wall:.0f} scenarios/s; {s['scenarios_per_s']:.0f}/s inside the sweep)")
PY
