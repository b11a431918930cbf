#!/usr/bin/env bash
# MPI benchmark (issue 3): Oxygen Post at 400x400, six axis views, mean frame
# time over the views at P = 1 and 2 (speedup), then how frame time changes
# with buffer depth and poll interval at P = 2 and, oversubscribed, P = 8,
# with the per-rank bytes and messages sent per frame.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
. bench/data.sh
data=${DATA:-$(bench_mesh oxygen_post_tet/post_tet.vtk build/data/oxygen_post_tet/post_tet.vtk)}
views=+x,-x,+y,-y,+z,-z
reps=${REPS:-3}
out=$(mktemp -d)
. bench/machine.sh; machine_line ", $(mpiexec --version | head -1)"
echo "mesh: $data, 400x400, views $views, median of $reps runs"
render() {  # P, label, rep, extra args
  local P=$1 label=$2 r=$3; shift 3
  # One rank per core where they fit (steadier timings); oversubscribed otherwise.
  if [ "$P" -le "$(nproc)" ]; then bind=(--bind-to core); else bind=(--oversubscribe --bind-to none); fi
  mpiexec "${bind[@]}" -n "$P" build/tetvr render "$data" --size 400x400 --view $views \
    --out '' --no-table --threads 1 --stats "$out/$label.$r.json" "$@" 2>/dev/null
}
report() {  # P, label
  local P=$1 label=$2
  python3 - "$out" "$label" "$reps" "$P" <<'PY'
import json, sys, statistics
d, label, reps, P = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
runs = [json.load(open(f"{d}/{label}.{r}.json")) for r in range(1, reps + 1)]
means = [statistics.mean(f["time_s"] for f in j["frames"]) for j in runs]
j = runs[means.index(statistics.median(means))]
msgs = [statistics.mean(f["ranks"][r]["counters"]["messages_sent"] for f in j["frames"]) for r in range(P)]
byts = [statistics.mean(f["ranks"][r]["counters"]["bytes_sent"] for f in j["frames"]) for r in range(P)]
share = max(r["counters"]["peak_unmerged_share"] for f in j["frames"] for r in f["ranks"])
print(f"{label:34s} P={P}  mean frame {statistics.median(means):.4f} s   "
      f"per rank per frame: {statistics.mean(msgs):8.0f} messages, {statistics.mean(byts)/1e6:7.2f} MB   "
      f"peak unmerged {100*share:.1f}% of received")
open(f"{d}/{label}.mean", "w").write(str(statistics.median(means)))
PY
}
run() {  # P, label, extra args
  local P=$1 label=$2; shift 2
  for r in $(seq "$reps"); do render "$P" "$label" "$r" "$@"; done
  report "$P" "$label"
}
# The speedup: 1 and 2 ranks alternate, so both see the same phases of the
# machine (its speed drifts by 10-20% over minutes).
for r in $(seq "$reps"); do render 1 "P=1" "$r"; render 2 "P=2 (default depth and poll)" "$r"; done
report 1 "P=1"; report 2 "P=2 (default depth and poll)"
python3 -c "import sys; a=float(open('$out/P=1.mean').read()); b=float(open('$out/P=2 (default depth and poll).mean').read()); print(f'speedup at 2 ranks: {a/b:.2f}')"
[ "${SPEEDUP_ONLY:-0}" = 1 ] && { rm -rf "$out"; exit 0; }
for P in 2 8; do
  for depth in 25 200 400 2000; do
    for poll in 1 4 64; do
      run $P "depth $depth poll $poll" --buffer-depth $depth --poll-interval $poll
    done
  done
done
rm -rf "$out"
