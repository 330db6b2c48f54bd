#!/usr/bin/env python3
"""ACO's cost per added light: the specialized GL-mode lighting pass of N
identical lights (N = 1..8) of each kind, compiled by `deferlight
shader-stats` on RADV's null devices (no GPU needed).

    python3 docs/experiments/gpu-light-cost/run.py [DEFERLIGHT_BINARY]

Writes docs/experiments/gpu-light-cost/light-cost.csv and prints a Markdown
table: per family and kind, ACO's inverse-throughput estimate of one wave
at N = 1 and N = 8 and the median growth per added light (N against N-1).
Compiler estimates, not run times.
"""
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

root = os.path.abspath(os.path.join(os.path.dirname(__file__), "../../.."))
binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "target/release/deferlight")
here = os.path.dirname(os.path.abspath(__file__))


def scene(path):
    with open(os.path.join(root, path)) as f:
        return json.load(f)


base = scene("assets/bench/one_directional.json")
base["gltf"] = os.path.join(root, "assets/bench", base["gltf"])
kinds = {
    "directional": scene("assets/bench/one_directional.json")["lights"][0],
    "point (attenuated)": scene("assets/bench/eight_point_attenuated.json")["lights"][0],
    "spot (attenuated)": scene("assets/bench/eight_spot_fog.json")["lights"][0],
}

with tempfile.TemporaryDirectory() as tmp:
    files = []
    for kind, light in kinds.items():
        for n in range(1, 9):
            s = dict(base)
            s["lights"] = [light] * n
            name = os.path.join(tmp, f"{kind.split()[0]}-{n}.json")
            with open(name, "w") as f:
                json.dump(s, f)
            files.append((kind, n, name))
    out = os.path.join(tmp, "stats.csv")
    subprocess.run([binary, "shader-stats", "--csv", out] + [f for _, _, f in files],
                   check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        rows = [r for r in csv.DictReader(f) if r["pipeline"] == "lighting"]

by_file = {f: (kind, n) for kind, n, f in files}
table = {}
with open(os.path.join(here, "light-cost.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["family", "kind", "lights", "vgprs", "spilled_sgprs", "waves_per_simd",
                "instructions", "inverse_throughput"])
    for r in rows:
        kind, n = by_file[r["scene"]]
        family = r["device"].replace("Null hardware (RADV ", "").rstrip(")")
        w.writerow([family, kind, n, r["vgprs"], r["spilled_sgprs"], r["waves_per_simd"],
                    r["instructions"], r["inverse_throughput"]])
        table.setdefault((family, kind), {})[n] = float(r["inverse_throughput"])

print("| family | light kind | inverse throughput, 1 light | 8 lights | per added light (median) |")
print("|---|---|---|---|---|")
for (family, kind), t in table.items():
    steps = [t[n] - t[n - 1] for n in range(2, 9)]
    print(f"| {family} | {kind} | {t[1]:g} | {t[8]:g} | {statistics.median(steps):g} |")
