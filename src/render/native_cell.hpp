// Native cells (hexahedra, voxels, wedges, pyramids) rendered with their own
// interpolation: a cell's ray segments come from the crossings of each
// pixel's ray with its faces, and each segment's colour from the exact
// emission-absorption integral of the cell's own field along it
// (docs/rendering_model.md, "Native cells").
//
// Watertightness. A face is a triangle (three distinct nodes: a plane, set
// up exactly as a tetrahedron's face) or a bilinear patch (four). Whether a
// pixel's ray crosses a face is the winding number of the face's projected
// boundary (its edges are straight lines on the screen) around the pixel
// centre, computed on the snapped fixed-point node positions with the exact
// integer edge functions and the (+eps, +eps^2) tie rule of the tetrahedra:
// cells that share a face, an edge or a vertex (tetrahedra included) make the
// same decision there. Where a patch crosses the ray, its depth comes from one
// canonical evaluation (from its smallest node id, towards the smaller of
// that node's two neighbours), the same bits from both sides.
#pragma once
#include <cstdint>
#include <vector>

#include "render/scan_converter.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr::render {

// Scan-converts native cell `slot` (tetvr::nativeSlots; VTK type `vtkType`)
// into segments appended to `out`, for the pixels of `rows` only. `constant`:
// the cell's value (cell data), or null (point data).
void scanConvertNative(const FrameContext& f, const uint32_t slot[8], int vtkType, const float* constant,
                       const RowBands& rows, std::vector<RaySegment>& out, ScanCounters& counters);

// Where a native cell lands this frame (its eight slots; see footprint()).
Footprint nativeFootprint(const FrameContext& f, const uint32_t slot[8]);

// The segment of a ray between two crossings of a native cell: the entry and
// exit depths along the view axis and the reference coordinates there.
struct NativeSegment {
  double dIn, dOut;
  double rIn[3], rOut[3];
};
// What the integral needs of a cell: its map and its field in monomial form
// (mesh/cell_map.hpp) and its shape.
struct NativeField {
  double map[8][3];
  double field[8];
  bool affine;       // the map is affine: reference coordinates are linear along a ray
  // How far reference coordinates stray from linear along a segment: at most
  // bend |dr|^2 in reference units for a segment of reference extent |dr|
  // (|J^-1| times the map's non-linear coefficients, a quarter for the
  // midpoint); and a bound on the field's change per unit of reference
  // coordinates.
  double bend, gradient;
  double inverse;    // a bound on |J^-1| (reference units per world unit)
  bool constant;     // cell data
  int shape;         // mesh::CellShape
  int interval;      // the TF interval holding every value of the cell (PreIntegrator::commonInterval), or -1
};
// The premultiplied RGBA of segment `s` on the ray of pixel (A, B) (eye-space
// offsets, see ViewTransform::rayA), `rayLength` world units per unit depth.
void integrateNative(const transfer::PreIntegrator& pre, const NativeField& cell, const NativeSegment& s, double A,
                     double B, bool parallel, double rayLength, float rgba[4]);

// Segment `s` (merge depths keyIn, keyOut) of pixel (px, py) under the
// frame's surfaces: dropped behind the opaque one, cut at it and split at the
// fragments inside (render/native_surface.cpp).
void emitNativeSurface(const FrameContext& f, const NativeField& cell, const NativeSegment& s, double keyIn,
                       double keyOut, int px, int py, double A, double B, double ray, std::vector<RaySegment>& out,
                       ScanCounters& counters);

// Any cell of `mesh` for the pixels of `rows`: a tetrahedron through the span
// kernels (scanConvertCell), a native cell through scanConvertNative.
template <class Sink>
inline void scanConvertMeshCell(const FrameContext& f, const TetMesh& mesh, uint32_t c, const float* cellValue,
                                const RowBands& rows, Sink& sink, ScanCounters& counters,
                                std::vector<RaySegment>& scratch) {
  const float* constant = cellValue ? cellValue + c : nullptr;
  if (mesh.isTet(c)) {
    scanConvertCell(f, mesh.cells[c], constant, rows, sink, counters, scratch);
    return;
  }
  uint32_t slot[8];
  const int nv = mesh.cellNodes(c, slot);
  if (f.spans->geom && f.spans->geom->cuts) {  // wholly behind the opaque surfaces: not set up
    const Footprint fp = nativeFootprint(f, slot);
    if (fp.kind == Footprint::Box && rows.all() &&
        behindSurfaces(f, slot, nv, int(fp.x0), int(fp.x1), int(fp.y0), int(fp.y1))) {
      ++counters.cells;
      ++counters.nativeCells;
      ++counters.cellsBehindSurface;
      return;
    }
  }
  scratch.clear();
  const uint64_t before = counters.segments;
  scanConvertNative(f, slot, mesh.cellTypes[c], constant, rows, scratch, counters);
  ++counters.nativeCells;
  counters.nativeSegments += counters.segments - before;
  for (const RaySegment& s : scratch) {
    float rgba[4] = {s.r, s.g, s.b, s.a};
    sink(pixelX(s.pixel), pixelY(s.pixel), s.zin, s.zout, rgba);
  }
}

// footprint() of any cell of `mesh`.
inline Footprint meshFootprint(const FrameContext& f, const TetMesh& mesh, uint32_t c) {
  if (mesh.isTet(c)) return footprint(f, mesh.cells[c].v);
  uint32_t slot[8];
  mesh.cellNodes(c, slot);
  return nativeFootprint(f, slot);
}

}  // namespace tetvr::render
