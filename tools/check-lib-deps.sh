#!/usr/bin/env bash
# Fails when the library an engine links (`deferlight`, default features,
# normal dependencies) would compile a crate of the measurement lab or the
# CLI (they belong to the `deferlight-cli` package in tools/), the
# verification crate or the test harness, or would turn on a feature that is
# not for engines (`host-gbuffer`, `bench-floors`).
set -euo pipefail
cd "$(dirname "$0")/.."
lab_only='plotters|indicatif|rayon|clap|anyhow|csv|deferlight-verify|deferlight-test-support|deferlight-cli'
tree="$(cargo tree -p deferlight -e normal --prefix none --format '{p}')"
found="$(echo "$tree" | awk '{print $1}' | grep -xE "$lab_only" | sort -u | tr '\n' ' ' || true)"
if [ -n "$found" ]; then
    echo "check-lib-deps: the deferlight library depends on lab/CLI/verification crates: $found" >&2
    echo "$tree" | grep -E "^($lab_only) " >&2 || true
    exit 1
fi
features="$(cargo tree -p deferlight -e features,normal --prefix none --format '{p} [{f}]' |
    awk '$1 == "deferlight" {print $NF}' | tr -d '[]' | sort -u)"
for f in host-gbuffer bench-floors; do
    if echo "$features" | tr ',' '\n' | grep -qx "$f"; then
        echo "check-lib-deps: an engine's build of deferlight turns on the feature $f" >&2
        exit 1
    fi
done
echo "check-lib-deps: the deferlight library compiles none of: ${lab_only//|/, }; features: ${features:-none}"
