#!/usr/bin/env bash
# One entry point for a fresh Debian/Ubuntu machine: installs what is missing
# (the Vulkan loader, lavapipe, the validation layer, shaderc and the glslang /
# SPIRV-Tools static libraries it links against, and a Rust toolchain), then
# does its job.
#
#   tools/run.sh render [ARGS...]   render a scene (default: assets/default.json -> deferlight.png)
#   tools/run.sh test   [ARGS...]   run every test on the Vulkan device (lavapipe without a GPU),
#                                   with the validation layer on; a missing device fails
#
# Paths in ARGS are relative to the directory you run it from.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
min_rust="1.87"

# fonts-dejavu-core: the labels of `deferlight report`'s plots.
packages=(mesa-vulkan-drivers libvulkan-dev vulkan-validationlayers libshaderc-dev glslang-dev spirv-tools fonts-dejavu-core)
command -v c++ >/dev/null 2>&1 || packages+=(g++)

rust_ok() {
    command -v cargo >/dev/null 2>&1 || return 1
    local v
    v="$(cargo --version | awk '{print $2}')"
    [ "$(printf '%s\n%s\n' "$min_rust" "$v" | sort -V | head -n1)" = "$min_rust" ]
}
[ -x "$HOME/.cargo/bin/cargo" ] && export PATH="$HOME/.cargo/bin:$PATH"
if ! rust_ok; then
    command -v curl >/dev/null 2>&1 || packages+=(curl ca-certificates)
fi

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

if ! rust_ok; then
    echo "run.sh: installing a Rust toolchain (>= $min_rust) with rustup" >&2
    curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
    export PATH="$HOME/.cargo/bin:$PATH"
fi

# Debian's static glslang/SPIRV-Tools libraries live in the multiarch dir.
multiarch="$(gcc -print-multiarch 2>/dev/null || true)"
[ -n "$multiarch" ] && export SHADERC_LIB_DIR="/usr/lib/$multiarch"

job="${1:-}"
shift || true
case "$job" in
    render)
        exec cargo run --manifest-path "$root/Cargo.toml" --release --quiet --bin deferlight -- render "$@"
        ;;
    test)
        # A GPU test that finds no device fails instead of skipping.
        export REQUIRE_GPU=1
        cd "$root"
        exec cargo test --workspace --no-fail-fast "$@"
        ;;
    *)
        echo "usage: tools/run.sh render [ARGS...] | tools/run.sh test [ARGS...]" >&2
        exit 2
        ;;
esac
