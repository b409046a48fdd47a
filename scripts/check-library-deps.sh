#!/usr/bin/env bash
# Fails when the library crate `copath` (and so every program that uses copath as a
# library) depends, by default, on a crate that belongs to the command line and its
# tools: argument parsing, plotting, progress bars, benchmarking, drawing, the
# service (its HTTP stack and database).
set -euo pipefail
cd "$(dirname "$0")/.."
tools='clap|plotters|png|indicatif|console|criterion|ctrlc|anyhow|tokio|axum|hyper|rusqlite|tracing-subscriber|ureq|copath-serve'
deps=$(cargo tree -p copath -e normal --prefix none --format '{p}' | sed 's/ .*//' | sort -u)
bad=$(grep -xE "$tools" <<<"$deps" || true)
if [ -n "$bad" ]; then
    echo "the library crate copath depends on tool crates: $(echo $bad)" >&2
    exit 1
fi
echo "library deps: copath pulls in $(wc -l <<<"$deps") crates, none of: ${tools//|/, }"
