#!/usr/bin/env bash
# The accuracy report at both lavapipe widths side by side: runs
# `deferlight stability --portable` at the default 256 bits and at
# LP_NATIVE_VECTOR_WIDTH=128, and prints one Markdown row per catalogue case,
# test scene and Mesa vector case: the device's error at each width and the
# portable bound (what the precision model allows any conformant device).
#
#   cargo build --release --bin deferlight
#   docs/experiments/llvmpipe-128/stability-widths.sh target/release/deferlight
set -euo pipefail
bin="${1:?usage: stability-widths.sh DEFERLIGHT_BINARY}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
env -u LP_NATIVE_VECTOR_WIDTH "$bin" stability --portable >"$out/256.txt"
LP_NATIVE_VECTOR_WIDTH=128 "$bin" stability --portable >"$out/128.txt"
python3 - "$out/256.txt" "$out/128.txt" <<'PY'
import re, sys

def parse(path):
    rows, case = {}, None
    for line in open(path):
        m = re.match(r"^(\S+)\s+max abs\s+(\S+)", line)
        if m:
            case = m.group(1)
            continue
        m = re.match(r"^\s+any device \(model\): worst\s+\S+, portable bound (\S+) \(this device (\S+),", line)
        if m and case:
            rows[case] = (float(m.group(2)), float(m.group(1)))
            case = None
            continue
        m = re.match(r"^(test scene|Mesa vector case) (\S+)\s+device (\S+)\s+any device within (\S+)", line)
        if m:
            rows[f"{m.group(1)} {m.group(2)}"] = (float(m.group(3)), float(m.group(4)))
    return rows

a, b = parse(sys.argv[1]), parse(sys.argv[2])
print("| case | error at 256 bits | error at 128 bits | portable bound |")
print("|---|---|---|---|")
worst = 0.0
for k in a:
    if k not in b:
        print(f"| {k} | {a[k][0]:.2e} | missing | {a[k][1]:.2e} |")
        continue
    print(f"| {k} | {a[k][0]:.2e} | {b[k][0]:.2e} | {a[k][1]:.2e} |")
    if a[k][1] > 0 and a[k][1] != float("inf"):
        worst = max(worst, b[k][0] / a[k][1])
same = sum(1 for k in a if k in b and a[k][0] == b[k][0])
print(f"\n{len(a)} rows; {same} with the same error at both widths; "
      f"the largest 128-bit error is {worst:.2f} of its portable bound")
PY
