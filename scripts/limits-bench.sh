#!/usr/bin/env bash
# Limits benchmark (issue 13): runs strategies and bounders with --time-limit 0, 0.5
# and 2 on large instances and prints, per run, the requested limit against the actual
# wall time and the peak memory (GNU time's maximum resident set size), then the worst
# overshoot and the worst peak. A benchmark, not a test: it asserts nothing.
#
#   scripts/limits-bench.sh [OUT_DIR=target/limits-bench]
#
# Environment (defaults in brackets):
#   LIMITS      time limits in seconds                  [0 0.5 2]
#   STRATEGIES  strategies run with bounder none (may be empty) [auto dp bnb astar-mst milp]
#   BOUNDERS    bounders run under bnb (may be empty)   [nearest local-search]
#   INSTANCES   labels of the instances below           [all of them]
#   KILL_AFTER  seconds past the limit before a run is killed (reported as killed,
#               its overshoot is then at least that)    [30]
#   MEM_CAP_MB  address-space cap per run (ulimit -v); a run that needs more aborts
#               and is reported with its exit code       [6000]
#   COPATH      the binary                              [target/release/copath, built]
#
# Instances (generated once into OUT_DIR, seeded, so reruns compare):
#   geo1k-m24 geo1k-m40 geo1k-m200 geo1k-m400   geometric graph of 1 000 nodes
#   grid40k-m2999                               grid of 40 000 nodes, |M| = 2 999
#   kroA100 ch150                               TSPLIB closed tours (data/tsplib)
set -euo pipefail
cd "$(dirname "$0")/.."

out=${1:-target/limits-bench}
limits=${LIMITS-0 0.5 2}
strategies=${STRATEGIES-auto dp bnb astar-mst milp}
bounders=${BOUNDERS-nearest local-search}
all_instances="geo1k-m24 geo1k-m40 geo1k-m200 geo1k-m400 grid40k-m2999 kroA100 ch150"
instances=${INSTANCES:-$all_instances}
kill_after=${KILL_AFTER:-30}
mem_cap_mb=${MEM_CAP_MB:-6000}
data=${COPATH_DATA_DIR:-data}/tsplib

if [ -z "${COPATH:-}" ]; then
  cargo build --release --quiet --bin copath
  target=${CARGO_TARGET_DIR:-target}
  COPATH=$target/release/copath
fi
[ -x /usr/bin/time ] || { echo "limits-bench: needs GNU time at /usr/bin/time" >&2; exit 2; }
mkdir -p "$out"

# The instance file of a label, generated on first use.
instance_file() {
  local label=$1 kind nodes m g dir
  case $label in
    kroA100|ch150) echo "$data/$label.tsp"; return ;;
    geo1k-m*) kind=geometric; nodes=1000; m=${label#geo1k-m} ;;
    grid40k-m*) kind=grid; nodes=40000; m=${label#grid40k-m} ;;
    *) echo "limits-bench: unknown instance $label" >&2; exit 2 ;;
  esac
  g=$out/$kind-$nodes.json
  [ -f "$g" ] || "$COPATH" gen graph --kind "$kind" --nodes "$nodes" --seed 1 --out "$g"
  dir=$out/$label
  if [ ! -d "$dir" ]; then
    "$COPATH" gen instances --graph "$g" --protocol random --pairs 1 --mandatory "$m" \
      --seed 1 --out "$dir" 2>/dev/null
  fi
  find "$dir" -name 'm*.json' | sort | head -n 1
}

results=$out/runs.tsv
: > "$results"
run() {
  local label=$1 file=$2 strategy=$3 bounder=$4 limit=$5 log=$out/time.log code
  local hard
  hard=$(python3 -c "print(float('$limit') + $kill_after)")
  set +e
  (
    ulimit -v $((mem_cap_mb * 1024))
    # TERM at the hard limit (KILL 5 s later): timeout then reaps copath, so GNU time
    # still sees its peak memory.
    exec /usr/bin/time -v -o "$log" timeout -s TERM -k 5 "$hard" \
      "$COPATH" solve "$file" --strategy "$strategy" --bounder "$bounder" --time-limit "$limit"
  ) > "$out/report.json" 2> "$out/stderr.txt"
  code=$?
  set -e
  python3 - "$label" "$strategy" "$bounder" "$limit" "$code" "$log" "$out/report.json" \
    "$out/stderr.txt" "$hard" >> "$results" <<'PY'
import json, re, sys
label, strategy, bounder, limit, code, log, report, stderr, hard = sys.argv[1:]
text = open(log).read()
def field(name):
    m = re.search(re.escape(name) + r": (.*)", text)
    return m.group(1).strip() if m else ""
wall = field("Elapsed (wall clock) time (h:mm:ss or m:ss)")
parts = [float(p) for p in wall.split(":")] if wall else [0.0]
secs = 0.0
for p in parts:
    secs = secs * 60 + p
rss_mib = int(field("Maximum resident set size (kbytes)") or 0) / 1024
status, m = "", ""
try:
    r = json.loads(open(report).read().strip().splitlines()[0])
    status = r.get("status", "")
    m = str(len(r.get("order") or [])) if r.get("order") is not None else ""
except Exception:
    err = open(stderr).read().strip().splitlines()
    status = "killed" if int(code) in (124, 137) else (err[-1][:60] if err else f"exit {code}")
print("\t".join([label, strategy, bounder, limit, f"{secs:.2f}",
                 f"{secs - float(limit):.2f}", f"{rss_mib:.0f}", code, status]))
PY
  tail -n 1 "$results" | awk -F'\t' '{printf "%-14s %-10s %-13s limit %-4s wall %7s s  over %7s s  peak %6s MiB  exit %-3s %s\n", $1, $2, $3, $4, $5, $6, $7, $8, $9}' >&2
}

for label in $instances; do
  file=$(instance_file "$label")
  for limit in $limits; do
    for s in $strategies; do
      run "$label" "$file" "$s" none "$limit"
    done
    for b in $bounders; do
      run "$label" "$file" bnb "$b" "$limit"
    done
  done
done

python3 - "$results" "$kill_after" <<'PY'
import sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1]) if l.strip()]
print("| instance | strategy | bounder | limit s | wall s | over s | peak MiB | exit | status |")
print("|---|---|---|---:|---:|---:|---:|---:|---|")
for r in rows:
    print("| " + " | ".join(r) + " |")
if rows:
    worst = max(rows, key=lambda r: float(r[5]))
    peak = max(rows, key=lambda r: float(r[6]))
    print()
    print(f"worst overshoot: {float(worst[5]):.2f} s ({worst[0]}, {worst[1]}+{worst[2]}, limit {worst[3]} s"
          + (f"; killed at limit + {sys.argv[2]} s" if worst[8] == "killed" else "") + ")")
    print(f"worst peak memory: {float(peak[6]):.0f} MiB ({peak[0]}, {peak[1]}+{peak[2]}, limit {peak[3]} s)")
    print(f"runs: {len(rows)}, within 0.1 s of the limit: {sum(float(r[5]) <= 0.1 for r in rows)}")
PY
