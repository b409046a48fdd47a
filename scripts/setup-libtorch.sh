#!/usr/bin/env bash
# Assembles a CPU-only libtorch for tch 0.27 (PyTorch 2.15.0) from PyPI wheels into
# `.libtorch/` at the repository root (git-ignored). Idempotent: a complete install is
# detected by its stamp file and left alone. Prints the LIBTORCH directory on stdout.
#
#   eval "$(scripts/setup-libtorch.sh --env)"   # exports LIBTORCH and LD_LIBRARY_PATH
#
# Only torch/include, libtorch_cpu.so, libc10.so, libgomp.so.1 and the two CUDA runtime
# libraries that libtorch_cpu.so loads (cudart, cupti) are kept, in the wheels' relative
# layout, so libtorch_cpu.so's RPATH finds them. `libtorch.so` is a symlink to
# `libtorch_cpu.so` (the wheel's own libtorch.so needs libtorch_cuda.so).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$root/.libtorch"
version="2.15.0"
stamp="$dest/.complete-$version"

want_env=0
[[ "${1:-}" == "--env" ]] && want_env=1

emit() {
    if (( want_env )); then
        echo "export LIBTORCH='$dest/torch'"
        echo "export LD_LIBRARY_PATH='$dest/torch/lib'\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
    else
        echo "$dest/torch"
    fi
}

if [[ -f "$stamp" ]]; then
    emit
    exit 0
fi

echo "copath: assembling libtorch $version (CPU) into $dest" >&2
work="$(mktemp -d "${TMPDIR:-/tmp}/copath-libtorch.XXXXXX")"
trap 'rm -rf "$work"' EXIT

cat > "$work/requirements.txt" <<REQ
torch==$version --hash=sha256:48c2d861134c0b5697c7602cb5ffa68f62a2989fdcd1717e593356f67996ca1e
nvidia-cuda-runtime==13.2.86 --hash=sha256:3498247680dfddce31bad102af7e3e26fc795342a3cac64722bb0fa95e7f60f0
nvidia-cuda-cupti==13.2.86 --hash=sha256:8fa29f15dd8336181f961764d9d95236fc6b931dd0c8fcf8cd70aab0c310b586
REQ

python3 -m pip download --quiet --no-deps --only-binary=:all: --require-hashes \
    --platform manylinux_2_28_x86_64 --platform manylinux_2_25_x86_64 \
    --platform manylinux_2_17_x86_64 --python-version 3.11 --implementation cp \
    --abi cp311 -r "$work/requirements.txt" -d "$work/wheels" >&2

stage="$work/stage"
mkdir -p "$stage"
python3 - "$work/wheels" "$stage" <<'PY'
import pathlib, sys, zipfile
wheels, stage = map(pathlib.Path, sys.argv[1:])
keep_lib = {
    "torch/lib/libtorch_cpu.so", "torch/lib/libc10.so", "torch/lib/libgomp.so.1",
    "nvidia/cu13/lib/libcudart.so.13", "nvidia/cu13/lib/libcupti.so.13",
}
found = set()
for whl in sorted(wheels.glob("*.whl")):
    with zipfile.ZipFile(whl) as z:
        for info in z.infolist():
            name = info.filename
            if name.startswith("torch/include/") or name in keep_lib:
                if info.is_dir():
                    continue
                z.extract(info, stage)
                if name in keep_lib:
                    found.add(name)
                    (stage / name).chmod(0o755)
missing = keep_lib - found
if missing:
    sys.exit(f"copath: wheels lack {sorted(missing)}")
PY
ln -s libtorch_cpu.so "$stage/torch/lib/libtorch.so"
echo "$version" > "$stage/torch/build-version"

rm -rf "$dest"
mv "$stage" "$dest"
touch "$stamp"
echo "copath: libtorch ready at $dest/torch" >&2
emit
