#!/usr/bin/env bash
# The cost of the portable math on lavapipe (docs/experiments/precision.md):
# two builds (old and new lighting.glsl, both with the NO_NC switch of the
# experiment patch), each with and without the NoContraction decorations,
# interleaved round after round; prints the lighting pass's GPU time of the
# last of --frames 4 per run.
#
#   docs/experiments/precision/ab-contraction.sh OLD_BUILD NEW_BUILD ROUNDS SCENE...
set -euo pipefail
old="${1:?old build}"; new="${2:?new build}"; rounds="${3:?rounds}"; shift 3
out="$(mktemp -d)"; trap 'rm -rf "$out"' EXIT
for ((r = 1; r <= rounds; r++)); do
  for s in "$@"; do
    for variant in "old nc" "old plain" "new nc" "new plain"; do
      set -- $variant "$@"; build="$old"; [ "$1" = new ] && build="$new"
      env_nc=(); [ "$2" = plain ] && env_nc=(NO_NC=1)
      t="$(env "${env_nc[@]}" "$build" --no-shader-cache render "$s" -o "$out/x.png" --frames 4 --width 1280 --height 720 2>&1 | grep -E '^lighting pass' | awk '{print $3}')"
      echo "$r $s $1-$2 $t"
      shift 2
    done
  done
done
