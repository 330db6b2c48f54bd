#!/usr/bin/env bash
# Counts the anonymous executable mappings (llvmpipe's JIT code) and the
# resident memory of a many-frame render, 3 s apart, twice:
#
#   docs/experiments/llvmpipe-128/jit-mappings.sh target/release/deferlight assets/tests/many_lights.json
#
# A steady render keeps both flat after warm-up; tiled many-light mode on
# lavapipe (Mesa 22.3) grows both every frame (docs/experiments/llvmpipe-128.md).
# With the patch bisect-tiled-frame.patch applied, DL_EXP=nofill,nosuper,
# notile,noshade,noquad (comma-separated) leaves that part of the tiled frame
# out (the image is wrong then; only the growth is of interest).
set -euo pipefail
bin="${1:?usage: jit-mappings.sh DEFERLIGHT_BINARY SCENE}"
scene="${2:?usage: jit-mappings.sh DEFERLIGHT_BINARY SCENE}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$bin" render "$scene" --width 64 --height 48 --frames 1000000 -o "$out/x.png" >/dev/null 2>"$out/err" &
pid=$!
count() { awk '$2 ~ /x/ && $6 == ""' "/proc/$pid/maps" | wc -l; }
rss() { awk '/VmRSS/ {print $2}' "/proc/$pid/status"; }
sleep 3
if ! kill -0 "$pid" 2>/dev/null; then
    echo "jit-mappings.sh: the render ended early:" >&2
    cat "$out/err" >&2
    exit 1
fi
a=$(count); ra=$(rss)
sleep 3
b=$(count); rb=$(rss)
kill "$pid"; wait "$pid" 2>/dev/null || true
echo "$scene DL_EXP=${DL_EXP:-}: JIT mappings $a -> $b, resident $ra -> $rb KiB in 3 s"
