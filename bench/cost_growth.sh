#!/usr/bin/env bash
# How cost grows (issue 5): mean frame time over seven views (six axis views
# and an oblique one) against cell count (generated wings, 50K to 2M cells, at
# 400x400) and against pixel count (Oxygen Post, 400^2 to 2048^2), at 1 and 2
# ranks; prints a table with the segments per frame and the time per segment
# and per cell, and plots both curves (docs/figures/cost_cells.png,
# docs/figures/cost_pixels.png, or $FIGURES).
set -euo pipefail
cd "$(dirname "$0")/.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
views=+x,-x,+y,-y,+z,-z,iso
work=build/cost_growth
figs=${FIGURES:-docs/figures}
cells=${CELLS:-50000 100000 200000 500000 1000000 2000000}
sizes=${SIZES:-400 800 1200 1600 2048}
. bench/data.sh
post=$(bench_mesh oxygen_post_tet/post_tet.vtk build/data/oxygen_post_tet/post_tet.vtk)
mkdir -p "$work" "$figs"
[ -x build/tetvr ] || make build
. bench/machine.sh; machine_line
render() {  # P, mesh, size, stats, extra args
  local P=$1 mesh=$2 size=$3 stats=$4; shift 4
  mpiexec --bind-to core -n "$P" build/tetvr render "$mesh" --size "${size}x${size}" --view $views \
    --out '' --no-table --stats "$stats" "$@" 2>/dev/null
}
for n in $cells; do
  mesh=$work/wing_$n.vtu
  [ -f "$mesh" ] || build/tetvr generate wing --cells "$n" --out "$mesh" >/dev/null
  for P in 1 2; do render $P "$mesh" 400 "$work/cells_${n}_p$P.json"; done
done
for s in $sizes; do
  for P in 1 2; do render $P "$post" "$s" "$work/pixels_${s}_p$P.json"; done
done
/usr/bin/python3 - "$work" "$figs" "$cells" "$sizes" <<'PY'
import json, statistics, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
work, figs, cells, sizes = sys.argv[1], sys.argv[2], sys.argv[3].split(), sys.argv[4].split()
def load(name):
    j = json.load(open(f"{work}/{name}.json"))
    t = statistics.mean(f["time_s"] for f in j["frames"])
    seg = statistics.mean(f["segments"] for f in j["frames"])
    return j["cells"], t, seg
def table(kind, keys, label):
    rows = []
    print(f"\n{label:>10s} {'cells':>9s} {'P':>2s} {'mean s/frame':>12s} {'segments':>10s} {'ns/segment':>10s} {'ns/cell':>8s}")
    for k in keys:
        for P in (1, 2):
            c, t, seg = load(f"{kind}_{k}_p{P}")
            rows.append((k, P, c, t, seg))
            print(f"{k:>10s} {c:9d} {P:2d} {t:12.4f} {seg:10.0f} {1e9 * t * P / seg:10.1f} {1e9 * t * P / c:8.1f}")
    return rows
rc = table("cells", cells, "wing")
rp = table("pixels", sizes, "pixels^1/2")
print("(ns per segment and per cell are rank-seconds: time x P)")
for rows, xs, xlabel, name, title in (
        (rc, lambda r: r[2], "cells", "cost_cells.png", "Generated wing, 400x400, 7 views"),
        (rp, lambda r: int(r[0]) ** 2, "pixels", "cost_pixels.png", "Oxygen Post (513,375 tets), 7 views")):
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for P in (1, 2):
        sel = [r for r in rows if r[1] == P]
        ax[0].loglog([xs(r) for r in sel], [r[3] for r in sel], "o-", label=f"{P} rank(s)")
        ax[1].semilogx([xs(r) for r in sel], [1e9 * r[3] * P / r[4] for r in sel], "o-", label=f"{P} rank(s)")
    ax[0].set_xlabel(xlabel); ax[0].set_ylabel("mean s per frame"); ax[0].legend(); ax[0].grid(True, which="both", alpha=.3)
    ax[1].set_xlabel(xlabel); ax[1].set_ylabel("rank-ns per segment"); ax[1].legend(); ax[1].grid(True, alpha=.3)
    ax[1].set_ylim(bottom=0)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(f"{figs}/{name}", dpi=90)
    print(f"wrote {figs}/{name}")
PY
