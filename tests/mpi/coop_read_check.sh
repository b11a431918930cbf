#!/usr/bin/env bash
# One .vtu read by every rank (docs/parallel.md, "Reading under mpiexec"):
# each one-piece .vtu in each layout (appended raw; zlib in 4 KiB blocks as
# VTK writes; tetvr's own one block per array; inline base64 as meshio and
# VTK write, compressed or not), rendered at 2, 3
# and 4 ranks from shares equals the one-process render (whose reader reads
# the whole file); with point data, cell data (per cell, and averaged onto
# the points), several fields, hexahedra native and split, a .pvd series. A truncated file
# and a corrupt block in one rank's share end every rank with one message
# naming the file. A legacy .vtk under mpiexec is read by rank 0 with a
# warning that points to `tetvr split`.
#   coop_read_check.sh TETVR WRITER MPIEXEC DATA SHARE OUTDIR
set -euo pipefail
tetvr=$1 writer=$2 mpiexec=$3 data=$4 share=$5 out=$6
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
common=(--size 64x56 --view +x,iso --early-termination 1 --no-table --out "")
"$writer" "$data/vtk_post_small/post.vtk" "$out/post_raw.vtu" raw
"$writer" "$data/vtk_post_small/post.vtk" "$out/post_zlib.vtu" zlib:4096
"$writer" "$data/fea_bracket_kiefer/dataset.vtu" "$out/bracket_zlib.vtu" zlib:4096
"$writer" "$share/data/bluntfin/bluntfinxyz.bin" "$out/fin_raw.vtu" raw "$share/data/bluntfin/bluntfinq.bin"
"$tetvr" generate wing --cells 3e4 --out "$out/wing.vtu" >/dev/null

# same NAME FILE NPS [render options]: one process, then NP ranks each.
same() {
  local name=$1 file=$2 nps=$3; shift 3
  "$tetvr" render "$file" "${common[@]}" "$@" --raw "$out/${name}_1.npy" 2>/dev/null
  for np in $nps; do
    "$mpiexec" -n "$np" "$tetvr" render "$file" "${common[@]}" "$@" --raw "$out/${name}_$np.npy" 2>"$out/${name}_$np.err"
    if grep -q "read by rank 0 alone" "$out/${name}_$np.err"; then
      echo "FAIL: $name at $np ranks was read by rank 0 alone"; cat "$out/${name}_$np.err"; exit 1
    fi
    for f in $(cd "$out" && ls "${name}_1"_*.npy | sed "s/^${name}_1//"); do
      "$tetvr" diff "$out/${name}_1$f" "$out/${name}_$np$f" --max-error 1e-6 >/dev/null ||
        { echo "FAIL: $name at $np ranks differs from one process ($f)"; exit 1; }
    done
    echo "coop_read_check: $name at $np ranks equals one process"
  done
}
same post_raw "$out/post_raw.vtu" "2 3 4"
same post_zlib "$out/post_zlib.vtu" "2 3 4"
same bracket_cells "$out/bracket_zlib.vtu" "2 3 4"
same bracket_c2p "$out/bracket_zlib.vtu" "3 4" --cell-to-point
same fin_hexahedra "$out/fin_raw.vtu" "2 3 4" --field Density
same fin_split "$out/fin_raw.vtu" "3" --field Density --split-cells
same fin_fields "$out/fin_raw.vtu" "2" --field Density,Pressure
same wing "$out/wing.vtu" "4"
same meshio_inline "$data/vtk_post_small/post_meshio.vtu" "2 3"  # inline base64 (meshio)
same vtk_inline_zlib "$data/fea_bracket_kiefer/dataset.vtu" "3"   # inline base64 zlib blocks (VTK)
# A series of two steps, the same mesh in two layouts: each step read in shares.
cat >"$out/series.pvd" <<PVD
<?xml version="1.0"?>
<VTKFile type="Collection" version="0.1"><Collection>
<DataSet timestep="0" part="0" file="post_raw.vtu"/>
<DataSet timestep="1" part="0" file="post_zlib.vtu"/>
</Collection></VTKFile>
PVD
"$mpiexec" -n 3 "$tetvr" render "$out/series.pvd" --size 64x56 --view +x --early-termination 1 --no-table --out "" \
  --raw "$out/series.npy"
for f in 000 001; do
  "$tetvr" diff "$out/series_$f.npy" "$out/post_raw_1_000.npy" --max-error 1e-6 >/dev/null ||
    { echo "FAIL: step $f of the series at 3 ranks differs from one process"; exit 1; }
done
echo "coop_read_check: a series of two .vtu at 3 ranks equals one process"
if "$tetvr" diff "$out/fin_fields_1_000.npy" "$out/fin_fields_1_001.npy" --max-error 1e-3 >/dev/null 2>&1; then
  echo "FAIL: the two fields rendered the same image"; exit 1
fi

# Errors: every rank ends, one message naming the file.
size=$(stat -c %s "$out/post_zlib.vtu")
head -c $((size * 2 / 3)) "$out/post_zlib.vtu" >"$out/truncated.vtu"
"$here/expect_failure.sh" "tetvr: error: .*truncated.vtu: .*(truncated|beyond)" \
  "$mpiexec" -n 3 "$tetvr" render "$out/truncated.vtu" "${common[@]}"
# A corrupt zlib block in the last rank's share of the connectivity only.
python3 - "$out/post_zlib.vtu" "$out/corrupt.vtu" <<'PY'
import re, struct, sys
data = bytearray(open(sys.argv[1], "rb").read())
head = data[:data.index(b"<AppendedData")].decode()
base = data.index(b"_", data.index(b"<AppendedData")) + 1
off = int(re.search(r'Name="connectivity"[^>]*offset="(\d+)"', head).group(1))
nb = struct.unpack_from("<Q", data, base + off)[0]
sizes = struct.unpack_from("<%dQ" % nb, data, base + off + 24)
at = base + off + 24 + 8 * nb + sum(sizes[:nb - 2])  # the block before the last
for k in range(2, 10):
    data[at + k] ^= 0xFF
open(sys.argv[2], "wb").write(data)
PY
"$here/expect_failure.sh" "tetvr: error: rank 2: .*corrupt.vtu: connectivity: corrupt zlib block" \
  "$mpiexec" -n 3 "$tetvr" render "$out/corrupt.vtu" "${common[@]}"
# Legacy .vtk: rank 0 reads it, with a warning.
"$mpiexec" -n 2 "$tetvr" render "$data/vtk_post_small/post.vtk" "${common[@]}" 2>"$out/legacy.err"
grep -q "post.vtk is read by rank 0 alone.*tetvr split" "$out/legacy.err" ||
  { echo "FAIL: no warning for a legacy .vtk under mpiexec"; cat "$out/legacy.err"; exit 1; }
echo "coop_read_check: all passed"
