#!/usr/bin/env bash
# Fails when the library an engine links (`deferlight`, default features,
# normal dependencies) would compile a crate of the measurement lab or the CLI:
# those belong to the `deferlight-cli` package in tools/.
set -euo pipefail
cd "$(dirname "$0")/.."
lab_only='plotters|indicatif|rayon|clap|anyhow|csv'
tree="$(cargo tree -p deferlight -e normal --prefix none --format '{p}')"
found="$(echo "$tree" | awk '{print $1}' | grep -xE "$lab_only" | sort -u | tr '\n' ' ' || true)"
if [ -n "$found" ]; then
    echo "check-lib-deps: the deferlight library depends on lab/CLI crates: $found" >&2
    echo "$tree" | grep -E "^($lab_only) " >&2 || true
    exit 1
fi
echo "check-lib-deps: the deferlight library compiles none of: ${lab_only//|/, }"
