#!/usr/bin/env bash
# Surfaces under mpiexec: a mesh split into pieces, each rank building the
# boundary and the isosurface of its own cells (shared faces matched over
# the ranks), gives the single-rank image: bit for bit with a clear volume
# (the surfaces alone: an opaque isosurface and the semi-transparent
# boundary), and within the volume's own 1e-6 with it.
#   surface_check.sh TETVR MPIEXEC DATA OUTDIR
set -euo pipefail
tetvr=$1 mpiexec=$2 data=$3 out=$4
mkdir -p "$out"
mesh=$data/vtk_post_small/post.vtk
echo '{"colors": [[0, 1, 1, 1], [2, 1, 1, 1]], "opacity": [[0, 0], [2, 0]]}' > "$out/clear.json"
"$tetvr" split "$mesh" --pieces 4 --out "$out/post.pvtu"
surfaces=(--surface iso:Pressure=1.1:orange --surface boundary --surface-opacity 1,0.3)
for tf in clear volume; do
  tfarg=(); [ $tf = clear ] && tfarg=(--tf "$out/clear.json")
  common=(--size 64x56 --view +x,iso --early-termination 1 --no-table --out "" "${tfarg[@]}" "${surfaces[@]}")
  "$tetvr" render "$out/post.pvtu" "${common[@]}" --raw "$out/${tf}_1.npy"
  for np in 2 3; do
    "$mpiexec" -n $np "$tetvr" render "$out/post.pvtu" "${common[@]}" --raw "$out/${tf}_$np.npy"
    for f in 000 001; do
      if [ $tf = clear ]; then
        "$tetvr" diff "$out/${tf}_1_$f.npy" "$out/${tf}_${np}_$f.npy" --max-error 0
      else
        "$tetvr" diff "$out/${tf}_1_$f.npy" "$out/${tf}_${np}_$f.npy" --max-error 1e-6
      fi
    done
  done
done
echo "surface_check: all passed"
