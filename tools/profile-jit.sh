#!/usr/bin/env bash
# Profiles the code lavapipe (llvmpipe) generates for a scene's passes, which
# has no symbols: renders the scene for many frames, samples the process with
# `perf record -p`, copies its anonymous executable mappings out of
# /proc/PID/mem while it runs and disassembles the largest one (the lighting
# shader's code) with objdump; tools/profile-jit.py then joins the samples
# with the listing (docs/experiments/throughput.md, section 6).
#
#   tools/profile-jit.sh target/release/deferlight assets/bench/eight_point_attenuated.json /tmp/prof [render args...]
#   python3 tools/profile-jit.py /tmp/prof
#
# Needs linux-perf and binutils, and permission to read the process's memory
# (root, or ptrace_scope 0).
set -euo pipefail
bin="${1:?usage: tools/profile-jit.sh DEFERLIGHT_BINARY SCENE OUT_PREFIX [RENDER_ARGS...]}"
scene="${2:?scene}"
pre="${3:?output prefix}"
shift 3
"$bin" render "$scene" -o "$pre.png" --frames 100 "$@" > "$pre.log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null || true' EXIT
sleep 7
perf record -p "$pid" -o "$pre.perf" sleep 3 > /dev/null 2>&1
grep "r-xp 00000000 00:00 0" "/proc/$pid/maps" | grep -v '\[vdso\]' > "$pre.maps"
python3 - "$pid" "$pre" <<'PY'
import sys
pid, pre = int(sys.argv[1]), sys.argv[2]
best = None
with open(f"/proc/{pid}/mem", "rb") as mem:
    for line in open(pre + ".maps"):
        a, b = (int(x, 16) for x in line.split()[0].split("-"))
        if best is None or b - a > best[1] - best[0]:
            mem.seek(a)
            best = (a, b, mem.read(b - a))
open(pre + ".bin", "wb").write(best[2])
open(pre + ".base", "w").write(f"{best[0]:x}")
PY
objdump -D -b binary -m i386:x86-64 --adjust-vma="0x$(cat "$pre.base")" "$pre.bin" > "$pre.asm"
echo "instructions $(grep -cP '^\s+[0-9a-f]+:\t' "$pre.asm"): vpminud $(grep -c vpminud "$pre.asm") (bounds-checked gathers), vpinsrd $(grep -c vpinsrd "$pre.asm"), vdivps $(grep -c vdivps "$pre.asm"), vsqrtps $(grep -c vsqrtps "$pre.asm")"
