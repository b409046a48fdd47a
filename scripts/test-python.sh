#!/usr/bin/env bash
# The Python package `copath` (python/): builds its wheel with maturin, installs it
# into a fresh virtualenv with what the tests need (python/requirements-test.txt:
# maturin, pytest, networkx, ray), runs clippy on the bindings and the pytest suite
# (python/tests: results against the `copath` binary, networkx, errors, the GIL,
# missions, Ray batches on a local 2-CPU Ray).
#
# The wheel is built in release in the workspace's target dir (CARGO_TARGET_DIR, else
# target/), so the Rust dependencies that `cargo test --workspace --release` built are
# reused; scripts/test.sh runs this after the default-build tests. Needs python3 (>= 3.9,
# with venv) and the network to PyPI for the first install (pip's cache after that).
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
python=${PYTHON:-python3}

venv=$(mktemp -d /tmp/copath-venv.XXXXXX)
trap 'rm -rf "$venv"' EXIT
t0=$SECONDS
echo "== python: fresh virtualenv in $venv ($("$python" --version))"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check -r python/requirements-test.txt
echo "   installed $(grep -cvE '^(#|$)' python/requirements-test.txt) packages in $((SECONDS - t0)) s"

t1=$SECONDS
echo "== python: maturin build --release (target dir $CARGO_TARGET_DIR)"
export PYO3_PYTHON="$venv/bin/python"
"$venv/bin/maturin" build --release --manifest-path python/Cargo.toml --interpreter "$venv/bin/python" \
    --out "$venv/wheels" --quiet
"$venv/bin/python" -m pip install -q --disable-pip-version-check --no-index --no-deps "$venv"/wheels/copath-*.whl
echo "   wheel $(basename "$venv"/wheels/copath-*.whl) built and installed in $((SECONDS - t1)) s"

echo "== python: cargo clippy -p copath-python --features python --release -- -D warnings"
cargo clippy -p copath-python --features python --all-targets --release -- -D warnings

# The tests compare with the command line of the same checkout: the binary that
# `cargo test --workspace --release` built (building it alone would unify features
# differently and rebuild half the tree).
export COPATH_BIN="$CARGO_TARGET_DIR/release/copath"
if [[ ! -x $COPATH_BIN ]]; then
    cargo build --release --bin copath
fi

t2=$SECONDS
echo "== python: pytest python/tests"
# Run from the tests' folder with the installed wheel (not the source tree's package).
cd "$repo/python/tests"
"$venv/bin/python" -m pytest -q -p no:cacheprovider .
echo "   pytest in $((SECONDS - t2)) s; the python step took $((SECONDS - t0)) s"
