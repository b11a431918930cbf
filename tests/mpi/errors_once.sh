#!/usr/bin/env bash
# Errors that every rank meets together are printed once (by rank 0), with
# exit 2 and no "(rank N)" copies interleaved: pieces that disagree across
# ranks (global ids on some only, an array's component count), a series
# step that does not hold the first step's mesh, a frame count past 10^9.
# Each piece is read by another rank (3 pieces at np 3).
#   errors_once.sh TETVR MPIEXEC OUTDIR
set -uo pipefail
tetvr=$1 mpiexec=$2 out=$3/errors_once
rm -rf "$out" && mkdir -p "$out" && cd "$out" || exit 1
piece() {  # piece NAME X0 IDS(4 words or "") VELCOMPONENTS
  local ids="" vel=""
  [ -n "$3" ] && ids="<DataArray type=\"Int64\" Name=\"GlobalNodeIds\" format=\"ascii\">$3</DataArray>"
  for _ in 1 2 3 4; do for ((c = 0; c < $4; ++c)); do vel+="1 "; done; done
  cat > "$1" <<VTU
<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0"><UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">$2 0 0 $(($2 + 1)) 0 0 $2 1 0 $2 0 1</DataArray></Points>
<Cells><DataArray type="Int64" Name="connectivity" format="ascii">0 1 2 3</DataArray>
<DataArray type="Int64" Name="offsets" format="ascii">4</DataArray><DataArray type="UInt8" Name="types" format="ascii">10</DataArray></Cells>
<PointData><DataArray type="Float64" Name="temp" format="ascii">0 1 2 3</DataArray>
<DataArray type="Float64" Name="vel" NumberOfComponents="$4" format="ascii">$vel</DataArray>$ids</PointData>
</Piece></UnstructuredGrid></VTKFile>
VTU
}
index() {  # index NAME PIECE...
  local name=$1; shift
  { echo '<?xml version="1.0"?><VTKFile type="PUnstructuredGrid"><PUnstructuredGrid><PPointData/>'
    for p in "$@"; do echo "<Piece Source=\"$p\"/>"; done
    echo '</PUnstructuredGrid></VTKFile>'; } > "$name"
}
piece a.vtu 0 "0 1 2 3" 3
piece b.vtu 5 "10 11 12 13" 3
piece c.vtu 10 "20 21 22 23" 3
piece noids.vtu 10 "" 3
piece vel2.vtu 10 "20 21 22 23" 2
index ids.pvtu a.vtu b.vtu noids.vtu
index comps.pvtu a.vtu b.vtu vel2.vtu
index abc.pvtu a.vtu b.vtu c.vtu
index cba.pvtu c.vtu b.vtu a.vtu
printf '<?xml version="1.0"?><VTKFile type="Collection"><Collection>\n<DataSet timestep="0" file="abc.pvtu"/><DataSet timestep="1" file="cba.pvtu"/>\n</Collection></VTKFile>\n' > series.pvd
status=0
check() {  # check PATTERN ARGS...
  local pattern=$1; shift
  local log rc n
  log=$(timeout 120 "$mpiexec" -n 3 "$tetvr" render "$@" --size 8x8 --out "" --no-table 2>&1)
  rc=$?
  n=$(grep -c "tetvr: error:" <<< "$log")
  if [ "$rc" -eq 0 ] || [ "$rc" -eq 124 ] || [ "$n" -ne 1 ] || ! grep -qE -- "$pattern" <<< "$log" || grep -q "(rank [0-9])$" <<< "$log"; then
    echo "errors_once: FAILED: render $* (exit $rc, $n error lines):"; echo "$log" | head -8; status=1
  else
    echo "errors_once: ok: $(grep "tetvr: error:" <<< "$log")"
  fi
}
check "some pieces carry global point ids" ids.pvtu
check "'vel' has 3 components in .*a.vtu, 2 in .*vel2.vtu" comps.pvtu
check "cba.pvtu: time step 1 does not hold the mesh of the first step" series.pvd
check "frames: more than 10\^9" abc.pvtu --orbit 1000000000 --field temp,vel
[ $status -eq 0 ] && echo "errors_once: all passed"
exit $status
