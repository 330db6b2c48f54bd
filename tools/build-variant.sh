#!/usr/bin/env bash
# Builds deferlight (release) with a patch applied and copies the binary to
# OUT, then reverts the patch: the experiment variants of docs/experiments/
# (e.g. docs/experiments/many-lights/tests-only.patch). Run from the
# repository root with a clean working tree.
#
#   tools/build-variant.sh PATCH OUT
set -euo pipefail
patch="${1:?usage: tools/build-variant.sh PATCH OUT}"
out="${2:?output binary}"
git apply "$patch"
trap 'git apply -R "$patch"' EXIT
cargo build --release --quiet -p deferlight-cli --bin deferlight
cp target/release/deferlight "$out"
