#!/usr/bin/env bash
# Parallel reading and series through the CLI: a mesh split into pieces and
# rendered at P ranks (each reading only its pieces) equals the single-file
# render; a .pvd series renders one frame per step; --field a,b one per field.
#   pvtu_check.sh TETVR MPIEXEC DATA OUTDIR
set -euo pipefail
tetvr=$1 mpiexec=$2 data=$3 out=$4
mkdir -p "$out"
mesh=$data/vtk_post_small/post.vtk
common=(--size 64x56 --view +x,iso --early-termination 1 --no-table --out "")
"$tetvr" render "$mesh" "${common[@]}" --raw "$out/single.npy"
for mode in slabs round-robin; do
  "$tetvr" split "$mesh" --pieces 4 --mode $mode --out "$out/post_$mode.pvtu"
  for np in 1 3 4; do
    "$mpiexec" -n $np "$tetvr" render "$out/post_$mode.pvtu" "${common[@]}" --raw "$out/p_${mode}_$np.npy" \
      --stats "$out/p_${mode}_$np.json"
    for f in 000 001; do
      "$tetvr" diff "$out/single_$f.npy" "$out/p_${mode}_${np}_$f.npy" --max-error 1e-6
    done
  done
done
# A series: the same mesh twice as a .pvd (two steps, listed out of time
# order). Both steps hold the same values, so this checks the collection and
# the step path; that setScalars lands new values on the right nodes is
# checked by --field a,b below (two different fields of one mesh) and by the
# unit tests Splits/Decomposition.* (against a freshly built renderer).
cat > "$out/series.pvd" <<PVD
<?xml version="1.0"?>
<VTKFile type="Collection" version="0.1"><Collection>
<DataSet timestep="1" part="0" file="post_slabs.pvtu"/>
<DataSet timestep="0" part="0" file="post_slabs.pvtu"/>
</Collection></VTKFile>
PVD
"$mpiexec" -n 2 "$tetvr" render "$out/series.pvd" --size 64x56 --view +x --early-termination 1 --no-table --out "" \
  --raw "$out/series.npy" --stats "$out/series.json"
"$tetvr" diff "$out/series_000.npy" "$out/single_000.npy" --max-error 1e-6
"$tetvr" diff "$out/series_001.npy" "$out/single_000.npy" --max-error 1e-6
grep -q '"set_scalars_s"' "$out/series.json"
slac=$data/slac_pillbox/slac_pillbox_tets.vtk
"$mpiexec" -n 2 "$tetvr" render "$slac" --field efield_magnitude,bfield_magnitude --size 48x48 --view +x --no-table \
  --out "" --raw "$out/fields.npy"
for f in efield_magnitude bfield_magnitude; do
  "$tetvr" render "$slac" --field $f --size 48x48 --view +x --no-table --out "" --raw "$out/field_$f.npy"
done
"$tetvr" diff "$out/fields_000.npy" "$out/field_efield_magnitude.npy" --max-error 1e-6
"$tetvr" diff "$out/fields_001.npy" "$out/field_bfield_magnitude.npy" --max-error 1e-6
if "$tetvr" diff "$out/fields_000.npy" "$out/fields_001.npy" --max-error 1e-3 2>/dev/null; then
  echo "FAIL: the two fields rendered the same image"; exit 1
fi
echo "pvtu_check: all passed"
