#!/usr/bin/env bash
# The cause of issue 25's heap corruption, with no deferlight code: llvmpipe
# (Mesa 22.3) shares its on-disk shader cache between vector widths. Runs the
# reproduction (tools/examples/llvmpipe_vs_outputs.rs) at 128 bits on a fresh
# cache, then at 256 bits and again at 128 bits on the same cache, then at
# 128 bits on a cache of its own:
#
#   cargo build --release -p deferlight-cli --example llvmpipe_vs_outputs
#   docs/experiments/llvmpipe-128/cache-width.sh [RUNS]
#
# Expected on Mesa 22.3.6: the 128-bit runs after the 256-bit one abort
# (glibc: "malloc(): invalid size (unsorted)"); the others are clean.
set -uo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
bin="$root/target/release/examples/llvmpipe_vs_outputs"
runs="${1:-3}"
[ -x "$bin" ] || { echo "build it first: cargo build --release -p deferlight-cli --example llvmpipe_vs_outputs" >&2; exit 1; }
cache="$(mktemp -d)"
trap 'rm -rf "$cache"' EXIT
unset MESA_SHADER_CACHE_DIR MESA_SHADER_CACHE_DISABLE
run() { # label width cache-dir
    local out rc
    out="$(XDG_CACHE_HOME="$3" LP_NATIVE_VECTOR_WIDTH="$2" "$bin" 2>&1)"; rc=$?
    echo "$1: exit $rc: $(echo "$out" | tail -n1)"
}
run "128 bits, fresh cache" 128 "$cache/shared"
rm -rf "$cache/shared"
run "256 bits, fills the cache" 256 "$cache/shared"
for i in $(seq "$runs"); do run "128 bits after 256, same cache ($i)" 128 "$cache/shared"; done
for i in $(seq "$runs"); do run "128 bits, its own cache ($i)" 128 "$cache/own"; done
