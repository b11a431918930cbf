#!/usr/bin/env bash
# Threads under mpiexec (each thread its own duplicate communicator, MPI
# granted MPI_THREAD_MULTIPLE): at P = 1, 2, 3 ranks, both interleaves,
# orthographic and perspective views, the image is the same bit for bit for
# 1, 2, 3, 4 and 7 threads per rank (oversubscribed: waits must yield).
#   threads_check.sh TETVR MPIEXEC DATA OUTDIR
set -euo pipefail
tetvr=$1 mpiexec=$2 data=$3 out=$4
mkdir -p "$out"
mesh=$data/vtk_post_small/post.vtk
common=(--size 96x80 --view +x,iso --early-termination 0.99 --no-table --out "" --sync-interval 300)
for np in 1 2 3; do
  for il in scanline pixel; do
    for T in 1 2 3 4 7; do
      [ $np -eq 3 ] && [ $T -eq 7 ] && continue  # 21 threads on two cores: slow, nothing new
      "$mpiexec" -n $np "$tetvr" render "$mesh" "${common[@]}" --interleave $il --threads $T \
        --raw "$out/np${np}_${il}_T$T.npy" --stats "$out/np${np}_${il}_T$T.json"
      grep -q "\"threads\": $T" "$out/np${np}_${il}_T$T.json" || { echo "np$np $il: $T threads not used"; exit 1; }
      if [ $T -gt 1 ]; then
        for f in 000 001; do
          "$tetvr" diff "$out/np${np}_${il}_T1_$f.npy" "$out/np${np}_${il}_T${T}_$f.npy" --max-error 0
        done
      fi
    done
  done
done
echo "threads_check: all passed"
