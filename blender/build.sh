#!/usr/bin/env bash
# Builds the Blender extension: the axdeform abi3 wheel (maturin, release) and
# target/blender/axdeform-<version>.zip — blender_manifest.toml at its root, the package's
# modules, the wheel under wheels/ — which Blender installs with Install from Disk or
# `blender --command extension install-file -r user_default target/blender/axdeform-<version>.zip`.
# Needs maturin (pip install maturin) on the PATH or MATURIN set.
set -euo pipefail
cd "$(dirname "$0")/.."
MATURIN="${MATURIN:-maturin}"
version="$(sed -n 's/^version = "\(.*\)"$/\1/p' blender/axdeform_blender/blender_manifest.toml | head -1)"
crate="$(sed -n 's/^version = "\(.*\)"$/\1/p' python/Cargo.toml | head -1)"
if [ "$version" != "$crate" ]; then
  echo "blender/build.sh: the manifest says $version, python/Cargo.toml $crate: keep them one version" >&2
  exit 1
fi
"$MATURIN" build --release -m python/Cargo.toml --quiet
wheel="$(ls -t target/wheels/axdeform-"$crate"-cp311-abi3-manylinux*_x86_64.whl | head -1)"
want="$(sed -n 's/^wheels = \["\.\/wheels\/\(.*\)"\]$/\1/p' blender/axdeform_blender/blender_manifest.toml)"
if [ "$(basename "$wheel")" != "$want" ]; then
  echo "blender/build.sh: built $(basename "$wheel") but the manifest names $want" >&2
  exit 1
fi
out=target/blender
stage="$(mktemp -d)"
trap 'rm -rf "$stage"' EXIT
mkdir -p "$out" "$stage/wheels"
cp blender/axdeform_blender/*.py blender/axdeform_blender/blender_manifest.toml "$stage/"
cp "$wheel" "$stage/wheels/"
rm -f "$out/axdeform-$version.zip"
python3 - "$stage" "$out/axdeform-$version.zip" <<'PY'
import pathlib, sys, zipfile
stage, zip_path = pathlib.Path(sys.argv[1]), sys.argv[2]
with zipfile.ZipFile(zip_path, "w", zipfile.ZIP_DEFLATED) as z:
    for f in sorted(stage.rglob("*")):
        if f.is_file():
            z.write(f, f.relative_to(stage).as_posix())
PY
echo "blender/build.sh: wrote $out/axdeform-$version.zip"
