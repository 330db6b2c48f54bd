#!/usr/bin/env python3
"""Joins the samples of tools/profile-jit.sh with its listing: the share of
samples in the generated shader code, which instructions they land on, how
many instructions move values to and from the stack, and the loops (backward
jumps) with their sizes and samples.

    python3 tools/profile-jit.py PREFIX
"""
import collections
import re
import subprocess
import sys

pre = sys.argv[1]
ips = subprocess.run(["perf", "script", "-i", pre + ".perf", "-F", "ip"],
                     capture_output=True, text=True, check=True).stdout.split()
samples = collections.Counter(int(x, 16) for x in ips)
total = sum(samples.values())
asm, order = {}, []
for line in open(pre + ".asm"):
    m = re.match(r"\s+([0-9a-f]+):\t[0-9a-f ]+\t(\S+)\s*(.*)", line)
    if m:
        a = int(m.group(1), 16)
        asm[a] = (m.group(2), m.group(3))
        order.append(a)
lo, hi = order[0], order[-1]
inside = sum(v for k, v in samples.items() if lo <= k <= hi)
print(f"samples {total}, in the shader code {inside} ({100 * inside / total:.1f}%)")
by = collections.Counter()
for k, v in samples.items():
    if k in asm:
        by[asm[k][0]] += v
print("by sampled instruction (% of the shader's samples):",
      [(m, round(100 * v / inside, 1)) for m, v in by.most_common(12)])
stack = [a for a, (_, ops) in asm.items() if "(%rsp)" in ops]
stack_samples = sum(samples.get(a, 0) for a in stack)
print(f"instructions {len(asm)}, {len(stack)} of them move values to or from the stack "
      f"({100 * stack_samples / inside:.1f}% of the samples)")
for a in order:
    op, ops = asm[a]
    m = re.match(r"0x([0-9a-f]+)$", ops)
    if op.startswith("j") and m and int(m.group(1), 16) < a:
        start = int(m.group(1), 16)
        n = sum(1 for x in order if start <= x <= a)
        s = sum(v for k, v in samples.items() if start <= k <= a)
        if s > 0.01 * inside:
            print(f"loop {start:x}-{a:x}: {n} instructions, {100 * s / inside:.1f}% of the samples")
