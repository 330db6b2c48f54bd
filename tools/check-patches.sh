#!/usr/bin/env bash
# Checks the experiment patches of docs/experiments (CI): every *.patch there
# is listed in docs/experiments/patches.txt with the commit it applies to,
# every listed patch exists, and each applies cleanly to its commit
# (`git apply --check` on a scratch index of that commit's tree; the working
# tree is not touched). Needs the repository's history (a clone, not a
# shallow one).
set -euo pipefail
cd "$(dirname "$0")/.."
list=docs/experiments/patches.txt
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
failed=0
listed="$(grep -v '^#' "$list" | awk 'NF {print $2}' | sort)"
present="$(cd docs/experiments && find . -name '*.patch' | sed 's|^\./||' | sort)"
for p in $(comm -13 <(echo "$listed") <(echo "$present")); do
    echo "check-patches: docs/experiments/$p is not listed in $list" >&2; failed=1
done
while read -r commit patch; do
    case "$commit" in ''|'#'*) continue ;; esac
    file="docs/experiments/$patch"
    if [ ! -f "$file" ]; then
        echo "check-patches: $list names $patch, which does not exist" >&2; failed=1; continue
    fi
    if ! git cat-file -e "$commit^{commit}" 2>/dev/null; then
        echo "check-patches: $patch: commit $commit is not in this clone's history" >&2; failed=1; continue
    fi
    if GIT_INDEX_FILE="$scratch/index" git read-tree "$commit" &&
        GIT_INDEX_FILE="$scratch/index" git apply --cached --check "$file" 2>"$scratch/err"; then
        echo "check-patches: $patch applies to ${commit:0:10}"
    else
        echo "check-patches: $patch does not apply to ${commit:0:10}:" >&2
        cat "$scratch/err" >&2; failed=1
    fi
done < "$list"
exit "$failed"
