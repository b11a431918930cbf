#!/usr/bin/env bash
# Runs a command that must fail: a non-zero exit within TIMEOUT s (default
# 30: no hang) and a line of its output matching PATTERN (grep -E). Prints
# "expect_failure: passed" with the exit code and the time taken.
#   expect_failure.sh PATTERN COMMAND...
set -uo pipefail
pattern=$1; shift
t0=$(date +%s.%N)
out=$(timeout "${TIMEOUT:-30}" "$@" 2>&1)
rc=$?
dt=$(echo "$(date +%s.%N) - $t0" | bc)
echo "$out" | tail -5
if [ "$rc" -eq 0 ]; then echo "expect_failure: FAILED: exit 0"; exit 1; fi
if [ "$rc" -eq 124 ]; then echo "expect_failure: FAILED: still running after ${TIMEOUT:-30} s"; exit 1; fi
if ! grep -qE -- "$pattern" <<<"$out"; then echo "expect_failure: FAILED: no line matches '$pattern'"; exit 1; fi
echo "expect_failure: passed (exit $rc after ${dt} s)"
