#!/usr/bin/env bash
# Renders every shipped and test scene (scene files and bare glTF files) to
# EXR with a given deferlight binary and prints one SHA-256 line per scene, so
# that two builds can be compared bit for bit after a restructure:
#
#   tools/render-all.sh target/release/deferlight /tmp/before > before.txt
#   (rebuild)
#   tools/render-all.sh target/release/deferlight /tmp/after  > after.txt
#   diff before.txt after.txt
#
# Further arguments go to every `render` (e.g. `--pipeline general`); with
# FORMAT=png the scenes render to PNG (the 8-bit output the device rounds)
# instead of EXR.
#
# Scenes render at 192x108 (the EXR holds the lighting pass's exact float32
# values); a scene the binary refuses is listed with its error's first line.
set -uo pipefail
bin="${1:?usage: tools/render-all.sh DEFERLIGHT_BINARY OUT_DIR}"
out="${2:?usage: tools/render-all.sh DEFERLIGHT_BINARY OUT_DIR}"
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")"
shift 2
ext="${FORMAT:-exr}"
mkdir -p "$out"
cd "$root"
scenes=$( (find assets tests/data/scenes -name '*.json' ! -name '*.labels.json'
           find assets tests/data/scenes tests/data/external/gltf-samples -name '*.gltf') | sort)
for s in $scenes; do
    name="$(echo "$s" | tr '/' '_')"
    if err="$("$bin" render "$s" -o "$out/$name.$ext" --width 192 --height 108 "$@" 2>&1 >/dev/null)"; then
        echo "$(sha256sum "$out/$name.$ext" | cut -d' ' -f1)  $s"
    else
        echo "error: $(echo "$err" | grep -v '^warning' | head -n1)  $s"
    fi
done
