#!/usr/bin/env bash
# Threads inside a rank (issue 12): Oxygen Post at 400x400, six axis views,
# mean frame time over the views, for
#   1T      one process, one thread (pinned to core 0)
#   2T      one process, two threads
#   2R      two ranks of one thread (mpiexec --bind-to core)
#   ceiling two independent one-thread renders at once, pinned to cores 0 and 1:
#           the throughput these two virtual cores really give (they do not
#           scale perfectly), as a speedup over 1T: 2 t(1T) / t(each of the pair)
# alternating over ROUNDS rounds (default 5), medians quoted, every speedup
# also as a fraction of the ceiling. Then the threads' imbalance and the
# duplicated cell set-ups at 2 threads, a sweep of the band height, and the
# oversubscribed 2 ranks x 2 threads and 4 ranks x 1 thread.
#   bench/threads.sh            (ROUNDS=7 BANDS="4 8 16 32" to change)
set -euo pipefail
cd "$(dirname "$0")/.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
. bench/data.sh
data=${DATA:-$(bench_mesh oxygen_post_tet/post_tet.vtk build/data/oxygen_post_tet/post_tet.vtk)}
rounds=${ROUNDS:-5}
bands=${BANDS:-4 8 12 16 24 32}
views=+x,-x,+y,-y,+z,-z
tetvr=build/tetvr
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
. bench/machine.sh; machine_line ", $(mpiexec --version | head -1)"
echo "mesh: $data, 400x400, views $views (mean frame over them), $rounds alternating rounds, medians"
render() {  # stats-file, then the command's prefix and extra render arguments after --
  local stats=$1; shift
  local pre=()
  while [ "$1" != "--" ]; do pre+=("$1"); shift; done
  shift
  "${pre[@]}" "$tetvr" render "$data" --size 400x400 --view $views --out '' --no-table --stats "$stats" "$@" 2>/dev/null
}
for r in $(seq "$rounds"); do
  render "$out/1T.$r.json" taskset -c 0 -- --threads 1
  render "$out/2T.$r.json" env -- --threads 2
  render "$out/2R.$r.json" mpiexec --bind-to core -n 2 -- --threads 1
  render "$out/pairA.$r.json" taskset -c 0 -- --threads 1 &
  render "$out/pairB.$r.json" taskset -c 1 -- --threads 1
  wait
done
for b in $bands; do
  for r in $(seq 3); do render "$out/band$b.$r.json" env -- --threads 2 --band-rows "$b"; done
done
for r in $(seq 3); do
  render "$out/2Rx2T.$r.json" mpiexec --oversubscribe --bind-to none -n 2 -- --threads 2
  render "$out/4Rx1T.$r.json" mpiexec --oversubscribe --bind-to none -n 4 -- --threads 1
done
python3 - "$out" "$rounds" "$bands" <<'PY'
import json, statistics, sys
d, rounds, bands = sys.argv[1], int(sys.argv[2]), sys.argv[3].split()
def load(label, r):
    return json.load(open(f"{d}/{label}.{r}.json"))
def mean_frame(j):
    return statistics.mean(f["time_s"] for f in j["frames"])
def med(label, n=rounds):
    return statistics.median(mean_frame(load(label, r)) for r in range(1, n + 1))
t1, t2, t2r = med("1T"), med("2T"), med("2R")
pair = statistics.median(statistics.mean([mean_frame(load("pairA", r)), mean_frame(load("pairB", r))])
                         for r in range(1, rounds + 1))
ceiling = 2 * t1 / pair
print(f"1 thread                   mean frame {t1:.4f} s")
print(f"2 threads, one process     mean frame {t2:.4f} s   speedup {t1 / t2:.2f} = {t1 / t2 / ceiling:.2f} of the ceiling")
print(f"2 ranks x 1 thread         mean frame {t2r:.4f} s   speedup {t1 / t2r:.2f} = {t1 / t2r / ceiling:.2f} of the ceiling")
print(f"ceiling (two 1-thread renders at once, cores 0 and 1): each {pair:.4f} s per frame, speedup {ceiling:.2f}")
print(f"2 threads against 2 ranks: {t2r / t2:.2f}x faster")
mem = {k: statistics.median(load(k, r)["peak_memory_bytes_rank0"] for r in range(1, rounds + 1)) / 2**20 for k in ("1T", "2T")}
print(f"peak memory of the process: 1 thread {mem['1T']:.1f} MiB, 2 threads {mem['2T']:.1f} MiB (+{100 * (mem['2T'] / mem['1T'] - 1):.1f}%)")
# Imbalance and duplicated set-ups at 2 threads (median round's file).
runs = [load("2T", r) for r in range(1, rounds + 1)]
means = [mean_frame(j) for j in runs]
j = runs[means.index(sorted(means)[len(means) // 2])]
ranks = [rk for f in j["frames"] for rk in f["ranks"]]
imb = [rk["thread_imbalance"] for rk in ranks]
setups = sum(rk["counters"]["cells_set_up"] for rk in ranks)
again = sum(rk["counters"]["cells_set_up_again"] for rk in ranks)
print(f"2 threads: bands of {j['settings']['band_rows']} rows; imbalance (max/mean busy) mean {statistics.mean(imb):.3f}, "
      f"worst frame {max(imb):.3f}; cells set up {setups / len(ranks):.0f} per frame, "
      f"{again / len(ranks):.0f} of them by both threads ({100 * again / max(1, setups - again):.1f}% more than one thread)")
print("band height sweep, 2 threads (median of 3):")
for b in bands:
    rs = [load(f"band{b}", r) for r in range(1, 4)]
    t = statistics.median(mean_frame(x) for x in rs)
    rk = [k for x in rs for f in x["frames"] for k in f["ranks"]]
    s = sum(k["counters"]["cells_set_up"] for k in rk)
    a = sum(k["counters"]["cells_set_up_again"] for k in rk)
    print(f"  {b:3s} rows: mean frame {t:.4f} s, imbalance {statistics.mean(k['thread_imbalance'] for k in rk):.3f}, "
          f"set-ups +{100 * a / max(1, s - a):.1f}%")
for label, what in (("2Rx2T", "2 ranks x 2 threads (oversubscribed)"), ("4Rx1T", "4 ranks x 1 thread (oversubscribed)")):
    print(f"{what:38s} mean frame {med(label, 3):.4f} s")
PY
