#!/usr/bin/env bash
# Fails when a test, script, example or source file reads a path outside the repository
# (the sibling `shared` folder that only developers' machines have): a fresh clone must
# pass the test suite on its own, reading data/ instead.
set -euo pipefail
cd "$(dirname "$0")/.."
pattern='\.\./shared'
hits=$(grep -rlE "$pattern" tests scripts src copath framework plugins solvers models generate examples benches python .ci 2>/dev/null \
    | grep -v '^scripts/check-self-contained.sh$' || true)
if [ -n "$hits" ]; then
    echo "these files name a path outside the repository (use data/): $hits" >&2
    exit 1
fi
echo "self-contained: no test, script or source names a path outside the repository"
