#!/usr/bin/env bash
# The README's main job, from a fresh clone:
#   1. assemble libtorch (scripts/setup-libtorch.sh) and build copath with `gcn`;
#   2. train the GCN on the scenario graph G2 (scenarios/g2.json) within a time budget
#      (TRAIN_SECS, default 600 s; the run stops at the budget and keeps its best
#      checkpoint);
#   3. draw the paper-protocol instances on G2 (the 20% farthest start/dest pairs,
#      |M| = 5..12, one mandatory set per pair and size);
#   4. benchmark dp, bnb with π (the paper's B&B), bnb with the 1-tree bound,
#      astar-mst and milp, the bnb ones without an initial bound, with local-search and
#      with the GCN (5-minute timeout per run, one run at a time);
#   5. measure the GCN itself (examples/gcn_bench.rs: latency, gaps, node visits).
# Everything lands in OUT (default docs/main-job): summary.md, time/nodes plots (SVG
# and PNG), results.jsonl, train.json (the training summary), gcn.md, the model
# g2.safetensors, and machine.txt. OUT is replaced only when every step succeeded.
set -euo pipefail
cd "$(dirname "$0")/.."

out="${1:-docs/main-job}"
train_secs="${TRAIN_SECS:-600}"
states="${STATES:-5000000}"
begin=$(date +%s)

libtorch_env="$(scripts/setup-libtorch.sh --env)"
eval "$libtorch_env"
echo "== cargo build --release --features gcn (and examples/gcn_bench)" >&2
cargo build --release --features gcn --bin copath --example gcn_bench
target_dir="${CARGO_TARGET_DIR:-target}"
bin="$target_dir/release/copath"

work="$(mktemp -d "${TMPDIR:-/tmp}/copath-main-job.XXXXXX")"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/report"

echo "== copath train on scenarios/g2.json (budget ${train_secs} s)" >&2
train_begin=$(date +%s)
"$bin" train --graph scenarios/g2.json --out "$work/report/g2.safetensors" \
    --states "$states" --time-limit "$train_secs" --seed 1 > "$work/report/train.json"
train_end=$(date +%s)

echo "== copath gen instances (paper protocol, |M| = 5..12)" >&2
"$bin" gen instances --graph scenarios/g2.json --protocol paper --mandatory 5..12 \
    --per-pair 1 --seed 1 --out "$work/instances"

echo "== copath bench" >&2
bench_begin=$(date +%s)
"$bin" bench --instances "$work/instances" \
    --strategies dp,bnb:pi,bnb,astar-mst,milp --bounders none,local-search,gcn \
    --model "$work/report/g2.safetensors" --time-limit 300 --out "$work/bench"
bench_end=$(date +%s)
cp "$work/bench"/* "$work/report/"

echo "== examples/gcn_bench" >&2
"$target_dir/release/examples/gcn_bench" scenarios/g2.json "$work/report/g2.safetensors" \
    20 5 12 1 > "$work/report/gcn.md"

# The reports name files by where they were made; name them by where they end up.
sed -i -e "s|$work/report/|$out/|g" -e "s|$work/instances|copath gen instances --graph scenarios/g2.json --protocol paper --mandatory 5..12 --per-pair 1 --seed 1|g" \
    "$work/report/summary.md" "$work/report/train.json"
sed -i -e "s|$work/instances/||g" "$work/report/results.jsonl"

end=$(date +%s)
{
    echo "command: scripts/main-job.sh $out (TRAIN_SECS=$train_secs STATES=$states)"
    echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //') x $(nproc)"
    echo "memory: $(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo)"
    echo "wall time: $((end - begin)) s in all; training $((train_end - train_begin)) s; bench $((bench_end - bench_begin)) s"
} > "$work/report/machine.txt"

rm -rf "$out.new"
mkdir -p "$(dirname "$out")"
cp -r "$work/report" "$out.new"
rm -rf "$out"
mv "$out.new" "$out"
echo "== report in $out" >&2
cat "$out/machine.txt" >&2
