#!/usr/bin/env bash
# Does the precision model's search find the worst case, or would a longer
# one find worse (docs/experiments/precision.md, "The search, longer")?
# Runs `deferlight stability --portable` with the default search and with
# longer ones under other seeds, and prints, per catalogue case, test scene
# and Mesa vector case, each search's worst error (portable bound / MARGIN)
# and the largest ratio of a longer search to the default one.
#
#   docs/experiments/precision/search-convergence.sh BUILD [RANDOM SEED]...
#   e.g. ... target/release/deferlight 64 2 64 3
set -euo pipefail
bin="${1:?deferlight binary}"; shift
out="$(mktemp -d)"; trap 'rm -rf "$out"' EXIT
runs=("default")
"$bin" stability --portable > "$out/default.txt"
while [ $# -ge 2 ]; do
  name="random $1 seed $2"
  "$bin" stability --portable --search-random "$1" --search-seed "$2" > "$out/$1-$2.txt"
  runs+=("$1-$2")
  shift 2
done
python3 - "$out" "${runs[@]}" <<'PY'
import re, sys
out, runs = sys.argv[1], sys.argv[2:]
def parse(path):
    rows, name = {}, None
    for line in open(path):
        m = re.match(r'^(\S+)\s+max abs', line)
        if m:
            name = m[1]
        m = re.search(r'any device \(model\): worst\s+(\S+),', line)
        if m and name:
            rows[name] = float(m[1])
        m = re.match(r'^(test scene|Mesa vector case) (\S+)\s.*any device within (\S+)', line)
        if m:
            rows[m[2]] = float(m[3]) / 2.0
    return rows
tables = [parse(f"{out}/{r}.txt") for r in runs]
print("| case | " + " | ".join(runs) + " | longest ÷ default |")
print("|---|" + "---:|" * (len(runs) + 1))
worst = 0.0
for name in tables[0]:
    vals = [t.get(name, float('nan')) for t in tables]
    base = vals[0]
    ratio = max(vals[1:]) / base if len(vals) > 1 and base > 0 and base != float('inf') else float('nan')
    if ratio == ratio:
        worst = max(worst, ratio)
    print(f"| {name} | " + " | ".join(f"{v:.3g}" for v in vals) + f" | {ratio:.3f} |")
print(f"\nlargest ratio of a longer search to the default: {worst:.3f}")
PY
