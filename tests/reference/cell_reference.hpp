// A float64 reference for native (non-tetrahedral) cells, written for the
// tests apart from the renderer's code path. Each cell's field is VTK's shape
// functions in VTK's node order (tetra 10, voxel 11, hexahedron 12, wedge 13,
// pyramid 14); at a point p the scalar is s(x^-1(p)). A ray's intervals
// inside a cell come from its crossings with the cell's faces (triangles, and
// bilinear patches for four-node faces), each interval confirmed by
// inverting the map; along an interval the reference coordinates are
// followed by Newton's method and the emission-absorption integral is
// computed adaptively, split where s crosses a TF control point.
//
// Accuracy: Newton to 1e-13 in reference coordinates; breakpoints (where s
// crosses a TF control value, and s's extrema between 16 samples per
// interval) to 1e-15 of the interval; between breakpoints c and tau are
// smooth in t and each piece is integrated by 8-node Gauss collocation,
// bisected until the two halves agree with the whole to 1e-11 per interval
// (share by length) in colour and alpha: a pixel is good to ~1e-9 before it
// is stored as float (measured: 3e-12 against 200000-step midpoint sums).
// Along a ray, a stretch that two cells both claim (a ray lying exactly in
// their shared face; cells abutting by rounding) is counted once, for the
// cell whose interval comes first (sorted by entry, exit, cell index): with
// point data both sides agree there; with cell data the choice is arbitrary,
// as it is on a ray lying in the mesh's outer faces. Tests of tie rules
// should keep pixel centres off the outer faces.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "reference/reference_integrator.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr::test {

struct RefCell {
  int type = 12;          // VTK cell type: 10, 11, 12, 13 or 14
  std::vector<Vec3> x;    // its nodes, in VTK's order
  std::vector<double> s;  // the point scalar at each node (unused for cell data)
};

// Nodes of a supported type (4, 8, 8, 6, 5); throws std::invalid_argument otherwise.
int refCellNodeCount(int type);
// The map and the field at reference coordinates xi (VTK's parametric coordinates).
Vec3 cellPoint(const RefCell& cell, Vec3 xi);
double cellScalar(const RefCell& cell, Vec3 xi);
// Whether xi lies in the type's reference cell, up to tol.
bool inReferenceCell(int type, Vec3 xi, double tol = 1e-12);
// Reference coordinates of p: true (xi set) when p lies in the cell. Newton
// from `guess` (the cell's centre when null), then from 27 starts spread over
// the reference cell when that does not land inside.
bool invertCellMap(const RefCell& cell, Vec3 p, Vec3& xi, const Vec3* guess = nullptr);

// The parts of a ray (t >= 0) inside a cell, sorted and disjoint.
struct RayInterval {
  double t0, t1;
};
std::vector<RayInterval> rayCellIntervals(const RefCell& cell, const Ray& ray);

// Integrates the cell's field over [t0, t1] of the ray and composites it
// under (C, T): C += T * colour, T *= transmittance.
void integrateCellInterval(const RefCell& cell, const Ray& ray, double t0, double t1, const TransferFunction& tf,
                           double C[3], double& T);

// One ray through every cell, front to back: premultiplied r, g, b and alpha.
// cellValues (one per cell) renders cell data, constant in each cell; null: point data.
std::array<double, 4> referenceRayCells(const std::vector<RefCell>& cells, const std::vector<double>* cellValues,
                                        const Ray& ray, const TransferFunction& tf);

// Images by the camera contract of docs/rendering_model.md (pixelRay), rays
// from t = 0 (the camera may be inside the mesh). Two threads, like referenceRender.
Image referenceRenderCells(const std::vector<RefCell>& cells, const Camera& cam, const TransferFunction& tf, int width,
                           int height);
Image referenceRenderCells(const std::vector<RefCell>& cells, const std::vector<double>& cellValues, const Camera& cam,
                           const TransferFunction& tf, int width, int height);

// The 3D cells of a grid (types 10 to 14) with a point array (its magnitude
// if it has several components); lower-dimensional cells are skipped, other
// 3D types throw std::invalid_argument.
std::vector<RefCell> refCellsFromGrid(const UnstructuredGrid& grid, const std::string& pointField);
// A cell array of the same grid, one value per cell refCellsFromGrid kept.
std::vector<double> cellValuesFromGrid(const UnstructuredGrid& grid, const std::string& cellField);

// What the reference had to do beyond the plain path (process-wide counts),
// so the tests can show it rarely needed its safety nets.
struct CellReferenceStats {
  unsigned long long inversions = 0;        // Newton solves
  unsigned long long fallbacks = 0;         // ... that needed the 27 starts
  unsigned long long missedCrossings = 0;   // inside changes that no face crossing explained (found by bisection)
  unsigned long long depthLimited = 0;      // adaptive pieces cut short at the depth limit
  unsigned long long overlaps = 0;          // intervals of two cells overlapping along a ray by more than rounding
};
CellReferenceStats cellReferenceStats();
void resetCellReferenceStats();

}  // namespace tetvr::test
