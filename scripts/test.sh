#!/usr/bin/env bash
# The whole test suite, as the README's two commands and CI run it:
#   1. the default, pure-Rust build (microlp is the MILP backend, the GCN runs in pure
#      Rust, training is off);
#      then the Python package (scripts/test-python.sh: the wheel built by maturin
#      into a fresh virtualenv, its pytest suite);
#   2. the same suite with every feature: `highs` (the HiGHS backend, built from
#      source) and `gcn` (training through libtorch, assembled from PyPI wheels by
#      scripts/setup-libtorch.sh into .libtorch/).
# Both use the release profile, so they share every dependency build. Around them:
# rustfmt's check first, then clippy (warnings denied) and rustdoc (warnings denied).
#
# HiGHS needs cmake and libclang to build. When either is missing and apt-get is
# available (Debian/Ubuntu, as root or through sudo), they are installed first
# (`cmake libclang1-14`, verified on Debian 12); elsewhere install them by hand, or run
# only step 1: `cargo test --workspace --release`.
set -euo pipefail
cd "$(dirname "$0")/.."

missing=()
command -v cmake >/dev/null 2>&1 || missing+=(cmake)
# bindgen loads libclang at build time; libclang-cpp does not count.
if ! ldconfig -p 2>/dev/null | grep -Eq 'libclang(-[0-9.]+)?\.so'; then
    missing+=(libclang1-14)
fi
if ((${#missing[@]})); then
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "scripts/test.sh: the highs feature needs ${missing[*]}; install them and rerun" >&2
        exit 1
    fi
    sudo=()
    [[ $(id -u) -eq 0 ]] || sudo=(sudo)
    echo "== installing ${missing[*]} (for the HiGHS build)"
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

echo "== scripts/check-library-deps.sh"
bash scripts/check-library-deps.sh
echo "== cargo fmt --all -- --check"
cargo fmt --all -- --check
echo "== cargo test --workspace --release"
cargo test --workspace --release
echo "== cargo run --release --example custom_constraint"
cargo run --release --example custom_constraint
echo "== scripts/test-python.sh"
# The Python package: its wheel (maturin, reusing this build's dependencies), pytest.
bash scripts/test-python.sh
echo "== scripts/setup-libtorch.sh"
# An assignment, so that a failing setup stops the script (set -e).
libtorch_env="$(scripts/setup-libtorch.sh --env)"
eval "$libtorch_env"
echo "== cargo test --workspace --release --features highs,gcn"
cargo test --workspace --release --features highs,gcn
echo "== cargo clippy --workspace --all-targets --release -- -D warnings"
cargo clippy --workspace --all-targets --release -- -D warnings
echo "== cargo doc --workspace --no-deps (warnings denied)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps
