#!/usr/bin/env bash
# Trains the general model shipped as models/general.safetensors (the `gnn` bounder's
# default): balanced data with exact labels on generated graphs of every
# `copath gen graph` family and size, plus the small real OpenStreetMap extract
# (directed, one-way streets). The Helsinki extract, the scenario graphs G1–G4 and
# TSPLIB are kept out of training, so the measurements in docs/gcn.md run on graphs
# the model has never seen.
#
#   scripts/train-general.sh [OUT_DIR]      # default: models/
#   TRAIN_SECS=720 SAMPLES=600000 scripts/train-general.sh /tmp/try
#
# Writes OUT_DIR/general.safetensors and OUT_DIR/general.train.json (the summary) only
# when training succeeds. Needs libtorch (scripts/setup-libtorch.sh); one libtorch
# thread, the data generation on every core.
set -euo pipefail
cd "$(dirname "$0")/.."

out="${1:-models}"
train_secs="${TRAIN_SECS:-780}"
samples="${SAMPLES:-400000}"
max_m="${MAX_MANDATORY:-18}"
seed="${SEED:-1}"

eval "$(scripts/setup-libtorch.sh --env)"
cargo build --release --features gcn --bin copath
bin="${CARGO_TARGET_DIR:-target}/release/copath"

work="$(mktemp -d "${TMPDIR:-/tmp}/copath-general.XXXXXX")"
trap 'rm -rf "$work"' EXIT
graphs=()
# kind nodes seed: seeds 101.. so that no evaluation graph (seeds 1..100) is reused.
for spec in "augv 60 101" "augv 300 102" "augv 1500 103" \
            "grid 400 104" "grid 4000 105" \
            "geometric 200 106" "geometric 2000 107" "geometric 10000 108" \
            "road 500 109" "road 5000 110" "road 20000 111"; do
    read -r kind nodes s <<<"$spec"
    f="$work/$kind-$nodes.json"
    "$bin" gen graph --kind "$kind" --nodes "$nodes" --seed "$s" --out "$f"
    graphs+=(--graph "$f")
done
graphs+=(--graph data/osm/test.osm.pbf)

mkdir -p "$out"
"$bin" train --arch gnn "${graphs[@]}" --out "$out/general.safetensors" \
    --max-mandatory "$max_m" --samples "$samples" --time-limit "$train_secs" \
    --data-share 0.25 --seed "$seed" --threads 1 > "$work/general.train.json"

mv "$work/general.train.json" "$out/general.train.json"
echo "wrote $out/general.safetensors and $out/general.train.json" >&2
