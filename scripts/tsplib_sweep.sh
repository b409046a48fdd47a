#!/usr/bin/env bash
# Solves every TSPLIB tour in the data folder with up to MAX cities by `bnb` with the
# 1-tree bound and the local-search bounder, and prints a markdown table:
# instance, cities, published optimum, status, cost, lower bound, tree nodes, seconds.
#   scripts/tsplib_sweep.sh [MAX_CITIES=101] [TIME_LIMIT_SECS=300]
set -euo pipefail
cd "$(dirname "$0")/.."
max=${1:-101}
limit=${2:-300}
data=${COPATH_DATA_DIR:-data}/tsplib
cargo build --release --quiet
echo "| instance | cities | published optimum | status | cost | lower bound | tree nodes | seconds |"
echo "|---|---:|---:|---|---:|---:|---:|---:|"
tail -n +2 "$data/OPTIMA.tsv" | while IFS=$'\t' read -r name dim _ _ opt _; do
  [ "$dim" -le "$max" ] || continue
  start=$(date +%s.%N)
  out=$(./target/release/copath solve "$data/$name.tsp" --strategy bnb --bounder local-search --time-limit "$limit" || true)
  end=$(date +%s.%N)
  python3 - "$name" "$dim" "$opt" "$start" "$end" "$out" <<'PY'
import json, sys
name, dim, opt, t0, t1, out = sys.argv[1:]
r = json.loads(out)
print(f"| {name} | {dim} | {opt} | {r['status']} | {r['cost']:g} | {r['lower_bound']:g} | {r['stats']['nodes']} | {float(t1) - float(t0):.2f} |")
PY
done
