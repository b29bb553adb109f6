#!/usr/bin/env bash
# Builds the page into web/dist/: the crate for wasm32 (profile `web`), its JS glue by
# wasm-bindgen-cli (the version in Cargo.lock), and the page's own files.
# Needs: rustup target add wasm32-unknown-unknown; cargo install wasm-bindgen-cli --version <Cargo.lock's>.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
target="${CARGO_TARGET_DIR:-$root/target}"
want="$(grep -A1 '^name = "wasm-bindgen"$' "$root/Cargo.lock" | sed -n 's/^version = "\(.*\)"$/\1/p')"
have="$(wasm-bindgen --version 2>/dev/null | awk '{print $2}' || true)"
if [ "$have" != "$want" ]; then
    echo "web/build.sh: wasm-bindgen-cli $want is needed (found: ${have:-none}): cargo install wasm-bindgen-cli --version $want" >&2
    exit 2
fi
cargo build --manifest-path "$root/Cargo.toml" -p axdeform-web --target wasm32-unknown-unknown --profile web
rm -rf "$here/dist.new"
mkdir -p "$here/dist.new/pkg"
wasm-bindgen --target web --no-typescript --out-dir "$here/dist.new/pkg" \
    "$target/wasm32-unknown-unknown/web/axdeform_web.wasm"
cp "$here/index.html" "$here/main.js" "$here/dist.new/"
# All or nothing: the old dist/ stays until the new one is whole.
rm -rf "$here/dist"
mv "$here/dist.new" "$here/dist"
wasm="$here/dist/pkg/axdeform_web_bg.wasm"
echo "web/build.sh: wrote $here/dist ($(stat -c %s "$wasm") bytes of wasm, $(gzip -9c "$wasm" | wc -c) gzipped)"
