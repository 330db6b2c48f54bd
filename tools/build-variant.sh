#!/usr/bin/env bash
# Builds an experiment variant of docs/experiments: deferlight (release) at
# the commit docs/experiments/patches.txt names for PATCH, with PATCH
# applied, copied to OUT; with BASE_OUT also the same commit without the
# patch (the variant's own "before"). The build happens in a scratch
# worktree of that commit, so the working tree is not touched:
#
#   tools/build-variant.sh docs/experiments/many-lights/tests-only.patch /tmp/variant /tmp/base
set -euo pipefail
patch="${1:?usage: tools/build-variant.sh PATCH OUT [BASE_OUT]}"
out="${2:?usage: tools/build-variant.sh PATCH OUT [BASE_OUT]}"
base_out="${3:-}"
root="$(cd "$(dirname "$0")/.." && pwd)"
patch="$(cd "$(dirname "$patch")" && pwd)/$(basename "$patch")"
rel="${patch#"$root"/docs/experiments/}"
commit="$(awk -v p="$rel" '$1 !~ /^#/ && $2 == p {print $1}' "$root/docs/experiments/patches.txt")"
if [ -z "$commit" ]; then
    echo "build-variant.sh: $rel is not listed in docs/experiments/patches.txt" >&2
    exit 1
fi
tree="$(mktemp -d)"
trap 'git -C "$root" worktree remove --force "$tree" >/dev/null 2>&1 || rm -rf "$tree"' EXIT
git -C "$root" worktree add --detach --quiet "$tree" "$commit"
multiarch="$(gcc -print-multiarch 2>/dev/null || true)"
[ -n "$multiarch" ] && export SHADERC_LIB_DIR="/usr/lib/$multiarch"
# One target folder for every variant, so a commit's dependencies build once.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target/variants}"
build() {
    (cd "$tree" && cargo build --release --quiet -p deferlight-cli --bin deferlight)
    cp "$CARGO_TARGET_DIR/release/deferlight" "$1"
}
if [ -n "$base_out" ]; then
    build "$base_out"
    echo "build-variant.sh: $base_out is commit ${commit:0:10}"
fi
git -C "$tree" apply "$patch"
build "$out"
echo "build-variant.sh: $out is commit ${commit:0:10} with $rel"
