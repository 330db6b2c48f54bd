#!/usr/bin/env bash
# The cost of the float controls and of the half-vector test on lavapipe:
# three variants interleaved round after round, each the lighting pass's GPU
# time of the last of --frames 4 at 1280x720 (docs/experiments/precision-controls.md):
# OLD (a build before both), NEW, and NEW with --float-controls none.
#
#   docs/experiments/precision/ab-controls.sh OLD_BUILD NEW_BUILD ROUNDS
set -euo pipefail
old="${1:?usage: ab-controls.sh OLD_BUILD NEW_BUILD ROUNDS}"
new="${2:?usage: ab-controls.sh OLD_BUILD NEW_BUILD ROUNDS}"
rounds="${3:?rounds}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for ((r = 1; r <= rounds; r++)); do
    for variant in old new new-none; do
        case "$variant" in
            old) cmd=("$old" render) ;;
            new) cmd=("$new" render) ;;
            new-none) cmd=("$new" render --float-controls none) ;;
        esac
        for s in assets/default.json assets/bench/eight_point_attenuated.json; do
            t="$("${cmd[@]}" "$s" -o "$out/x.png" --frames 4 --width 1280 --height 720 2>&1 |
                grep -E '^lighting pass' | tr '\n' ' ')"
            echo "round $r  $variant  $s  $t"
        done
    done
done
