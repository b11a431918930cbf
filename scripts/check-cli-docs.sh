#!/usr/bin/env bash
# docs/cli.md and the CLI's --help agree: every option a subcommand's --help
# lists is in that subcommand's entry of docs/cli.md, and every option the
# entry names is in --help. (`view` is checked when TETVR_PYTHON can run it.)
#   scripts/check-cli-docs.sh [TETVR] [DOC]
set -uo pipefail
tetvr=${1:-build/tetvr}
doc=${2:-"$(dirname "$0")/../docs/cli.md"}
status=0
# Here-strings, not pipes: under pipefail a `grep -q` that exits at its first match
# can end the writer with SIGPIPE and turn a match into a miss.
subs=(render info generate diff simulate plot split)
if "$tetvr" view --help >/dev/null 2>&1; then subs+=(view); else echo "check-cli-docs: skipping view (no Python viewer here)"; fi
for sub in "${subs[@]}"; do
  # The entry: from its "- `tetvr SUB" bullet to the next bullet at the same level.
  entry=$(awk -v s="- \`tetvr $sub " 'index($0, s) == 1 { on = 1; print; next } on && /^- `tetvr / { exit } on && /^[^ ]/ && !/^- / { exit } on { print }' "$doc")
  [ -n "$entry" ] || { echo "check-cli-docs: docs/cli.md has no entry for tetvr $sub"; status=1; continue; }
  help=$("$tetvr" "$sub" --help 2>&1)
  want=$(echo "$help" | grep -oE '(^|[ ,[])--[a-z][a-z0-9-]+' | grep -oE -- '--[a-z][a-z0-9-]+' | grep -v -- '--help' | sort -u)
  have=$(echo "$entry" | grep -oE -- '--[a-z][a-z0-9-]+' | sort -u)
  for o in $want; do
    grep -qx -- "$o" <<<"$have" || { echo "check-cli-docs: tetvr $sub $o is in --help, not in docs/cli.md"; status=1; }
  done
  for o in $have; do
    grep -qx -- "$o" <<<"$want" || { echo "check-cli-docs: docs/cli.md names tetvr $sub $o, which --help does not list"; status=1; }
  done
done
[ $status = 0 ] && echo "check-cli-docs: passed (${subs[*]})"
exit $status
