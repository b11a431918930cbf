#!/usr/bin/env bash
# A rank killed with SIGKILL mid-frame ends the job: mpiexec must exit
# non-zero within 10 s of the kill (the other ranks are waiting in the
# exchange or a checkpoint). Prints the time from the kill to the end.
#   killed_rank.sh TETVR MPIEXEC MESH
set -uo pipefail
tetvr=$1 mpiexec=$2 mesh=$3
"$mpiexec" -n 3 "$tetvr" render "$mesh" --orbit 400 --size 300x300 --out '' --no-table --threads 1 &
job=$!
# Wait until the ranks are rendering (three processes, past start-up).
for _ in $(seq 100); do
  [ "$(pgrep -f -- "--orbit 400 --size 300x300" -c)" -ge 4 ] && break
  sleep 0.1
done
sleep 1.5
victim=$(pgrep -f -- "^$tetvr render $mesh --orbit 400" | tail -1)  # a rank, not mpiexec
[ -n "$victim" ] || { echo "killed_rank: no rank found"; exit 1; }
t0=$(date +%s.%N)
kill -9 "$victim"
for _ in $(seq 150); do
  kill -0 "$job" 2>/dev/null || break
  sleep 0.1
done
if kill -0 "$job" 2>/dev/null; then
  echo "killed_rank: the job still runs 15 s after the kill"
  pkill -9 -f -- "--orbit 400 --size 300x300"
  exit 1
fi
wait "$job"
rc=$?
t1=$(date +%s.%N)
elapsed=$(python3 -c "print(f'{$t1 - $t0:.2f}')")
echo "killed_rank: mpiexec exited $rc, $elapsed s after the kill"
[ "$rc" -ne 0 ] || { echo "killed_rank: exit code 0 after a killed rank"; exit 1; }
python3 -c "import sys; sys.exit(0 if $elapsed <= 10 else 1)" || { echo "killed_rank: too slow"; exit 1; }
echo "killed_rank: passed"
