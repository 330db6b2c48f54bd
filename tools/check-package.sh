#!/usr/bin/env bash
# Packages the crates a release publishes (CI): `cargo package` builds each
# from its .crate alone, as crates.io would, so a file the build needs but
# the package leaves out fails here. Then checks that the library's package
# holds no test data, assets or experiments (what an engine downloads).
# Extra arguments go to cargo (e.g. --allow-dirty on a working tree).
set -euo pipefail
cd "$(dirname "$0")/.."
packages=(-p shaderc-link -p deferlight -p deferlight-verify -p deferlight-cli)
cargo package "${packages[@]}" "$@"
list="$(cargo package -p deferlight --list "$@")"
bad="$(echo "$list" | grep -E '^(tests|assets|docs/experiments|docs/results|tools|verify)/' || true)"
if [ -n "$bad" ]; then
    echo "check-package: the library's package holds files that are not the library's:" >&2
    echo "$bad" >&2
    exit 1
fi
size="$(stat -c %s target/package/deferlight-[0-9]*.crate)"
echo "check-package: 4 packages build from their .crate files; the library's: $(echo "$list" | wc -l) files, $size bytes"
