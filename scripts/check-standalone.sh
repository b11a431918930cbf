#!/usr/bin/env bash
# The repository stands alone: no test, script, example, build file or
# document names a path outside it (the shared data folder that sits beside
# some working copies, an absolute home or work directory, or a climb out of
# the tree). Only the benchmarks (bench/) may read the shared data folder, with a
# fallback to the repository's data (bench/data.sh). Run by ctest
# (standalone.no_outside_paths).
#   scripts/check-standalone.sh [SOURCE_DIR]
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
# Patterns of a path outside the tree: the shared folder one level up, its data, a Python
# join to "shared", /work/, /home/, and ../../ (above the repository from
# its top-level folders).
up='\.\./'
pattern="${up}shared"'|shared/data|SHARED_DATA|["'"'"']shared["'"'"']|/work/|/home/|\.\./\.\./'
if [ -d .git ] || [ -f .git ]; then
  files=$(git ls-files --cached --others --exclude-standard -- . ':!bench/*' ':!scripts/check-standalone.sh')
else
  files=$(find . -path './build*' -prune -o -path ./bench -prune -o -path ./.git -prune -o -type f -print |
          grep -v '^./scripts/check-standalone.sh$')
fi
bad=0
while IFS= read -r f; do
  [ -f "$f" ] || continue
  # Text files only (data/ holds binary meshes).
  grep -Iq . "$f" 2>/dev/null || continue
  if hits=$(grep -n -E "$pattern" "$f"); then
    while IFS= read -r h; do echo "check-standalone: $f:$h: names a path outside the repository"; done <<< "$hits"
    bad=1
  fi
done <<< "$files"
[ "$bad" = 0 ] || { echo "check-standalone: failed (only bench/ may read the shared data folder, with a fallback)"; exit 1; }
echo "check-standalone: passed"
