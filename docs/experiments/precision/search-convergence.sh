#!/usr/bin/env bash
# Does the precision model's search find the worst case, or would a longer
# one find worse (docs/experiments/precision.md, "The search, longer")?
# Runs `deferlight stability --portable` with the default search and with
# longer ones under other seeds, and prints, per catalogue case, test scene
# and Mesa vector case, each search's worst error and the largest ratio of a
# longer search to the default one. Cases named in NOT_PORTABLE are left
# out; a case that failed or was not modelled in a run shows as such.
# The raw outputs stay in $OUT if it is set.
#
#   docs/experiments/precision/search-convergence.sh BUILD [RANDOM SEED]...
#   e.g. ... target/release/deferlight 64 2 64 3
set -uo pipefail
bin="${1:?deferlight binary}"; shift
if [ -n "${OUT:-}" ]; then out="$OUT"; mkdir -p "$out"; else
  out="$(mktemp -d)"; trap 'rm -rf "$out"' EXIT; fi
runs=("default")
"$bin" stability --portable > "$out/default.txt" || echo "default search: a case failed (see the table)" >&2
while [ $# -ge 2 ]; do
  "$bin" stability --portable --search-random "$1" --search-seed "$2" > "$out/$1-$2.txt" \
    || echo "random $1 seed $2: a case failed (see the table)" >&2
  runs+=("$1-$2")
  shift 2
done
python3 - "$out" "${runs[@]}" <<'PY'
import math, re, sys
out, runs = sys.argv[1], sys.argv[2:]
# The CLI prints scenes' and Mesa cases' portable bounds, which are
# precision::MARGIN times the worst error.
MARGIN = 2.0
def parse(path):
    rows, name = {}, None
    for line in open(path):
        m = re.match(r'^(\S+)\s+max abs', line)
        if m:
            name = m[1]
        m = re.search(r'any device \(model\): worst\s+(\S+),', line)
        if m and name:
            rows[name] = None if 'not portable:' in line else float(m[1])
        m = re.match(r'^(test scene|Mesa vector case) (\S+)\s.*?  (any device within|FAIL: portable bound|not modelled)(.*)', line)
        if m:
            if m[3] == 'not modelled':
                rows[m[2]] = 'not modelled'
            else:
                v = float(m[4].split()[0]) / MARGIN
                rows[m[2]] = v if m[3].startswith('any') else f'FAIL {v:.3g}'
    return rows
tables = [parse(f"{out}/{r}.txt") for r in runs]
names = [n for n, v in tables[0].items() if v is not None]
fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else ('missing' if v is None else v)
print("| case | " + " | ".join(runs) + " | longest ÷ default |")
print("|---|" + "---:|" * (len(runs) + 1))
worst = 0.0
for name in names:
    vals = [t.get(name) for t in tables]
    nums = [v for v in vals if isinstance(v, float)]
    ratio = float('nan')
    if len(nums) == len(vals) and len(vals) > 1 and 0 < vals[0] < math.inf:
        ratio = max(vals[1:]) / vals[0]
        worst = max(worst, ratio)
    print(f"| {name} | " + " | ".join(fmt(v) for v in vals) + f" | {ratio:.3f} |")
print(f"\nlargest ratio of a longer search to the default: {worst:.3f}")
PY
