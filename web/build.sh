#!/usr/bin/env bash
# Builds the page into web/dist/: the crate for wasm32 (profile `web`), its JS glue by
# wasm-bindgen-cli (the version in Cargo.lock), and the page's own files. What it needs and
# lacks it gets once: the wasm target (rustup), and wasm-bindgen-cli of Cargo.lock's version,
# built into target/tools/ (~3 min once) unless one is on PATH.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
target="${CARGO_TARGET_DIR:-$root/target}"
if ! rustc --print target-libdir --target wasm32-unknown-unknown 2>/dev/null | xargs -I{} test -d {}; then
    command -v rustup >/dev/null || { echo "web/build.sh: the wasm32-unknown-unknown target is missing and there is no rustup to add it" >&2; exit 2; }
    echo "web/build.sh: adding the wasm32-unknown-unknown target" >&2
    rustup target add wasm32-unknown-unknown >&2
fi
want="$(grep -A1 '^name = "wasm-bindgen"$' "$root/Cargo.lock" | sed -n 's/^version = "\(.*\)"$/\1/p')"
tools="$target/tools/wasm-bindgen-$want"
version_of() { "$1" --version 2>/dev/null | awk '{print $2}'; }
bindgen="$(command -v wasm-bindgen || true)"
if [ -z "$bindgen" ] || [ "$(version_of "$bindgen")" != "$want" ]; then
    bindgen="$tools/bin/wasm-bindgen"
    if [ "$(version_of "$bindgen")" != "$want" ]; then
        echo "web/build.sh: building wasm-bindgen-cli $want into $tools (once)" >&2
        CARGO_PROFILE_RELEASE_OPT_LEVEL=1 CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 \
            cargo install --quiet --root "$tools" wasm-bindgen-cli --version "$want" --bin wasm-bindgen >&2
    fi
fi
cargo build --manifest-path "$root/Cargo.toml" -p axdeform-web --target wasm32-unknown-unknown --profile web
rm -rf "$here/dist.new"
mkdir -p "$here/dist.new/pkg"
"$bindgen" --target web --no-typescript --out-dir "$here/dist.new/pkg" \
    "$target/wasm32-unknown-unknown/web/axdeform_web.wasm"
cp "$here/index.html" "$here/main.js" "$here/dist.new/"
# All or nothing: the old dist/ stays until the new one is whole.
rm -rf "$here/dist"
mv "$here/dist.new" "$here/dist"
wasm="$here/dist/pkg/axdeform_web_bg.wasm"
echo "web/build.sh: wrote $here/dist ($(stat -c %s "$wasm") bytes of wasm, $(gzip -9c "$wasm" | wc -c) gzipped)"
