#!/usr/bin/env bash
# A second device configuration: lavapipe with 4-wide vectors
# (LP_NATIVE_VECTOR_WIDTH=128, "llvmpipe (LLVM ..., 128 bits)") instead of
# its default 8, whose compiled code differs. Runs the GPU tests that take
# little time there, with the validation layer on (the test harness requires
# it), and renders every shipped scene and figure:
#
#   tools/test-lavapipe-128.sh
#
# After `tools/run.sh test` (it reuses that build and its environment
# setup; .ci/run calls both). The 128-bit run gets a Mesa shader cache of its
# own (docs/lavapipe.md): the program and the test harness see to it.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
[ -x "$HOME/.cargo/bin/cargo" ] && export PATH="$HOME/.cargo/bin:$PATH"
multiarch="$(gcc -print-multiarch 2>/dev/null || true)"
[ -n "$multiarch" ] && export SHADERC_LIB_DIR="/usr/lib/$multiarch"
export REQUIRE_GPU=1
export LP_NATIVE_VECTOR_WIDTH=128
lavapipe="$(ls /usr/share/vulkan/icd.d/lvp_icd.*.json 2>/dev/null | head -n1 || true)"
if [ -z "$lavapipe" ]; then
    echo "test-lavapipe-128.sh: lavapipe is not installed (mesa-vulkan-drivers)" >&2
    exit 1
fi
export VK_DRIVER_FILES="$lavapipe"
# --workspace, as tools/run.sh test builds them, so nothing is rebuilt. The
# test programs that run alone, then the chosen subjects (modules) of the
# gathered ones; lab's stability is the catalogue, each case within its
# portable bound.
cargo test --workspace --no-fail-fast --test lavapipe_cache --test soak
cargo test --workspace --no-fail-fast --test gpu --test lab -- \
    mesa_vectors_gpu:: scenes_reference:: device_class:: many_lights:: external_device:: engine_gbuffer:: \
    stability::
# The test profile, which tools/run.sh test built the program with (the
# dev profile's debug info differs, and would rebuild every crate).
cargo build --quiet --workspace --profile test --bin deferlight
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
failed=0
export DEFERLIGHT_SHADER_CACHE="$root/target/spirv-cache"
scenes=$(ls assets/*.json assets/bench/*.json assets/figures/*.json | grep -v '\.labels\.json$')
for s in "" $scenes; do
    if target/debug/deferlight render $s --validation --width 256 --height 144 \
        -o "$out/x.png" >"$out/log" 2>&1; then
        echo "128 bits: rendered ${s:-the default scene}"
    else
        echo "128 bits: FAILED ${s:-the default scene}:" >&2
        cat "$out/log" >&2
        failed=1
    fi
done
exit "$failed"
