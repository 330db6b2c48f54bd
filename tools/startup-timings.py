#!/usr/bin/env python3
"""Cold against warm SPIR-V disk cache, from `deferlight render --timings`
(docs/startup.md). Usage, from the repository root after
`cargo build --release -p deferlight-cli`:

    python3 tools/startup-timings.py [RUNS]

For each scene, RUNS cold runs (the cache folder removed first) interleaved
with RUNS warm runs (the same folder again); prints the median of every
phase as a Markdown table, the totals' spread, then runs with the cache
off, with a VkPipelineCache file, and with --frames 3 (the first frame
against a warm one). The cache folder is /tmp/dl-startup-cache.
"""
import json
import os
import re
import shutil
import statistics
import subprocess
import sys

BIN = "target/release/deferlight"
CACHE = "/tmp/dl-startup-cache"
PIPELINE_CACHE = "/tmp/dl-startup-pipelines.bin"
SCENES = [
    ("default scene, 320x180", ["assets/default.json", "-o", "/tmp/dl-x.png", "--width", "320", "--height", "180"]),
    ("eight_spot_fog, 640x360", ["assets/bench/eight_spot_fog.json", "-o", "/tmp/dl-y.png", "--width", "640", "--height", "360"]),
]


def run(args, env_extra):
    env = dict(os.environ)
    env.update(env_extra)
    out = subprocess.run([BIN, "render", *args, "--timings", "--json"], env=env,
                         capture_output=True, text=True, check=True).stdout
    timings = json.loads(out)["timings"]
    rows = {p["phase"]: p["ms"] for p in timings["phases"]}
    rows["total"] = timings["total_ms"]
    return rows, "\n".join(timings["notes"])


def med(rows, key):
    return statistics.median(r.get(key, 0.0) for r in rows)


def cold_warm(name, args, n):
    cold, warm = [], []
    for _ in range(n):
        shutil.rmtree(CACHE, ignore_errors=True)
        cold.append(run(args, {"DEFERLIGHT_SHADER_CACHE": CACHE})[0])
        warm.append(run(args, {"DEFERLIGHT_SHADER_CACHE": CACHE})[0])
    print(f"## {name}: render {' '.join(args)} ({n} cold and {n} warm runs, interleaved)\n")
    print("| phase | cold median ms | warm median ms |")
    print("|---|---:|---:|")
    for key in cold[0]:
        print(f"| {key} | {med(cold, key):.1f} | {med(warm, key):.1f} |")
    for label, rows in (("cold", cold), ("warm", warm)):
        totals = sorted(round(r["total"]) for r in rows)
        print(f"\n{label} totals: {totals}")
    print()


def extras(args, n):
    off = [run(args + ["--no-shader-cache"], {})[0] for _ in range(n)]
    print(f"--no-shader-cache: total {med(off, 'total'):.1f} ms, "
          f"shader compile {med(off, 'shader compile (shaderc)'):.1f} ms")
    if os.path.exists(PIPELINE_CACHE):
        os.remove(PIPELINE_CACHE)
    both = {"DEFERLIGHT_SHADER_CACHE": CACHE, "DEFERLIGHT_PIPELINE_CACHE": PIPELINE_CACHE}
    run(args, both)
    print(f"VkPipelineCache file after one run: {os.path.getsize(PIPELINE_CACHE)} bytes")
    with_pc, without = [], []
    for _ in range(n):
        with_pc.append(run(args, both)[0])
        without.append(run(args, {"DEFERLIGHT_SHADER_CACHE": CACHE})[0])
    print(f"VkPipelineCache file after {n + 1} runs: {os.path.getsize(PIPELINE_CACHE)} bytes")
    for key in ["pipeline creation (Vulkan)", "frame 1: gbuffer pass", "frame 1: shade pass", "total"]:
        print(f"  {key}: with the pipeline cache {med(with_pc, key):.1f} ms, without {med(without, key):.1f} ms")
    firsts, warms = [], []
    for _ in range(n):
        rows, out = run(args + ["--frames", "3"], {"DEFERLIGHT_SHADER_CACHE": CACHE})
        m = re.search(r"warm\) passes: gbuffer ([0-9.]+) ms, shade ([0-9.]+) ms", out)
        firsts.append(rows)
        warms.append((float(m.group(1)), float(m.group(2))))
    print(f"--frames 3: frame 1 gbuffer {med(firsts, 'frame 1: gbuffer pass'):.1f} ms, "
          f"shade {med(firsts, 'frame 1: shade pass'):.1f} ms; frame 3 gbuffer "
          f"{statistics.median(w[0] for w in warms):.1f} ms, shade "
          f"{statistics.median(w[1] for w in warms):.1f} ms")


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 11
    for name, args in SCENES:
        cold_warm(name, args, n)
    extras(SCENES[0][1], n)


if __name__ == "__main__":
    main()
