#!/usr/bin/env bash
# Alternates deferlight builds on one light-count sweep point, round after
# round, and prints each build's culling and lighting times (medians of the
# sweep's runs), so that machine drift hits every build alike: the
# interleaved figures of docs/experiments/many-lights.md.
#
#   tools/ab-sweep.sh ROUNDS BUILD... [-- BENCH_ARGS...]
#   e.g. tools/ab-sweep.sh 2 /tmp/before target/release/deferlight -- \
#        --lights 4096 --mode tiled --runs 10 --warmup 1
#
# A build with an experiment's patch applied: tools/build-variant.sh.
set -euo pipefail
rounds="${1:?usage: tools/ab-sweep.sh ROUNDS BUILD... [-- BENCH_ARGS...]}"
shift
builds=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do builds+=("$1"); shift; done
[ $# -gt 0 ] && shift
for ((r = 1; r <= rounds; r++)); do
    for build in "${builds[@]}"; do
        "$build" bench assets/bench/many_lights.json --no-shader-cache "$@" 2>&1 \
            | grep -E '^(tiled|brute) ' | sed "s|^|round $r  $build  |"
    done
done
