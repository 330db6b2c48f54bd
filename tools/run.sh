#!/usr/bin/env bash
# One entry point for a fresh Debian/Ubuntu machine: installs what is missing
# (the Vulkan loader, lavapipe, the validation layer, shaderc and the glslang /
# SPIRV-Tools static libraries it links against), then does its job.
#
#   tools/run.sh render [ARGS...]   render a scene (default: assets/default.json -> deferlight.png)
#   tools/run.sh test   [ARGS...]   run every test on the Vulkan device (lavapipe without a GPU),
#                                   with the validation layer on; a missing device fails
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(mesa-vulkan-drivers libvulkan-dev vulkan-validationlayers libshaderc-dev glslang-dev spirv-tools)
command -v c++ >/dev/null 2>&1 || packages+=(g++)

missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "run.sh: installing ${missing[*]}" >&2
    if [ "$(id -u)" -eq 0 ]; then sudo=(); elif command -v sudo >/dev/null; then sudo=(sudo); else
        echo "run.sh: need root or sudo to install: ${missing[*]}" >&2; exit 1; fi
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if ! command -v cargo >/dev/null 2>&1; then
    if [ -x "$HOME/.cargo/bin/cargo" ]; then export PATH="$HOME/.cargo/bin:$PATH"; else
        echo "run.sh: installing the Rust toolchain with rustup" >&2
        curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
        export PATH="$HOME/.cargo/bin:$PATH"
    fi
fi

# Debian's static glslang/SPIRV-Tools libraries live in the multiarch dir.
if command -v dpkg-architecture >/dev/null 2>&1; then
    export SHADERC_LIB_DIR="/usr/lib/$(dpkg-architecture -qDEB_HOST_MULTIARCH)"
fi

job="${1:-}"
shift || true
case "$job" in
    render)
        exec cargo run --release --quiet --bin deferlight -- render "$@"
        ;;
    test)
        # A GPU test that finds no device fails instead of skipping.
        export REQUIRE_GPU=1
        exec cargo test --no-fail-fast "$@"
        ;;
    *)
        echo "usage: tools/run.sh render [ARGS...] | tools/run.sh test [ARGS...]" >&2
        exit 2
        ;;
esac
