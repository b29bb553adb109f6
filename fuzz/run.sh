#!/usr/bin/env bash
# Runs each fuzz target for a bounded time (default 60 s each): bash fuzz/run.sh [SECONDS]
# Needs cargo-fuzz (cargo install cargo-fuzz). libFuzzer's sanitizer flags are nightly-only;
# RUSTC_BOOTSTRAP lets the one stable toolchain here accept them. A crash is saved under
# fuzz/artifacts/<target>/ — turn it into a case in tests/fuzz_parsers.rs, tests/mesh_io.rs or tests/rig_errors.rs.
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
for target in rig obj ply gltf; do
  RUSTC_BOOTSTRAP=1 cargo fuzz run "$target" "corpus/$target" -- -max_total_time="$secs" -max_len=4096
done
