#!/usr/bin/env bash
# Alternates two deferlight builds (say, before and after a change) on the
# same scenes, round after round, and prints each run's G-buffer and
# lighting pass (GPU timestamps of the last of --frames 4), so that machine
# drift hits both builds alike: the "alternating builds" figures of
# docs/experiments/throughput.md.
#
#   tools/ab-render.sh BUILD_A BUILD_B ROUNDS SCENE... [-- RENDER_ARGS...]
#   e.g. tools/ab-render.sh /tmp/before target/release/deferlight 3 \
#        assets/default.json assets/bench/eight_point_attenuated.json -- --width 1920 --height 1080
set -euo pipefail
a="${1:?usage: tools/ab-render.sh BUILD_A BUILD_B ROUNDS SCENE... [-- RENDER_ARGS...]}"
b="${2:?build B}"
rounds="${3:?rounds}"
shift 3
scenes=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do scenes+=("$1"); shift; done
[ $# -gt 0 ] && shift
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for ((r = 1; r <= rounds; r++)); do
    for build in "$a" "$b"; do
        for s in "${scenes[@]}"; do
            t="$("$build" render "$s" -o "$out/x.png" --frames 4 "$@" 2>&1 | grep -E '^(gbuffer|lighting) pass' | tr '\n' ' ')"
            echo "round $r  $build  $s  $t"
        done
    done
done
