// Triangle surfaces tetvr draws itself (issue 24): a mesh's boundary or a
// wall of it, a surface file, an isosurface, and the rasteriser that turns
// them into the opaque layer and the fragments a frame composites with its
// volume (tetvr/surfaces.hpp). docs/surfaces.md describes the sources, the
// rasteriser's rules and the CLI.
//
//   tetvr::SurfaceMesh wall = tetvr::boundarySurface(mesh, &walls, transport);
//   tetvr::SurfaceMesh iso = tetvr::isosurface(mesh, values, 0.5);
//   tetvr::FrameGeometry g = tetvr::rasterizeSurfaces({{wall, {}}, {iso, style}}, camera, 800, 600);
//   tetvr::Image img = renderer.render(camera, tf, g);
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "tetvr/camera.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/surfaces.hpp"
#include "tetvr/transport.hpp"
#include "tetvr/vec3.hpp"

namespace tetvr {

// An indexed triangle mesh. Points are float, as the volume's nodes are
// (a boundary face lies exactly where the cells' faces do).
struct SurfaceMesh {
  std::string source;              // what it came from, for messages
  std::vector<float> points;       // x y z per point
  std::vector<uint32_t> triangles; // 3 point indices per triangle
  std::vector<float> scalars;      // optional: 1 per point (empty: none)
  std::vector<float> normals;      // optional: 3 per point, shading normals (empty: each triangle's own)

  size_t pointCount() const { return points.size() / 3; }
  size_t triangleCount() const { return triangles.size() / 3; }
  Vec3 point(size_t i) const { return {points[3 * i], points[3 * i + 1], points[3 * i + 2]}; }
  Bounds bounds() const;
  // Counts, indices and finite coordinates; throws InputError naming `source`.
  void validate() const;
  // Appends `other` (its indices shifted past this mesh's points).
  void append(const SurfaceMesh& other);
};

// Per-point normals: each point's adjacent triangles' normals, weighted by
// their areas (smooth shading; isosurfaces get them).
void computePointNormals(SurfaceMesh& surface);

// ---- sources -------------------------------------------------------------

// Which faces a boundary surface keeps. With `cellValues` (one per cell) only
// the cells whose value lies in [lo, hi] count, and the surface is the
// boundary of their region (ParaView's Threshold, then Extract Surface).
// With `values` (one per node) the mesh's boundary faces whose every corner's
// value lies in [lo, hi] are kept (a wall: a no-slip wall's zero velocity, a
// body's tag). Neither: the whole boundary.
struct BoundarySelection {
  const std::vector<float>* values = nullptr;      // per node
  const std::vector<float>* cellValues = nullptr;  // per cell
  double lo = 0, hi = 0;
};

// The faces of `mesh` used by exactly one cell, as triangles (a quadrilateral
// face of a hexahedron, voxel, wedge or pyramid as two, split at its
// lexicographically smallest corner), each wound so that its normal points
// out of its cell. Faces are matched by their corners' exact coordinates, so
// coincident duplicate points (a grid's seam) make no inner boundary, and
// under several ranks a face that two ranks' parts share is not boundary:
// with a `transport` of P > 1 ranks each candidate face goes to an owner
// rank (by a hash of its key) which counts its uses over every rank. The
// union over the ranks equals the one-process boundary of the whole mesh;
// each rank returns its own faces. Collective when `transport` is given.
SurfaceMesh boundarySurface(const TetMesh& mesh, const BoundarySelection& select = {}, Transport* transport = nullptr);

// The isosurface `value` of a field (one value per node of `mesh`):
// marching tetrahedra, exact for linear cells (each triangle's corners lie on
// the edges' exact crossings). Native cells (hexahedra, voxels, wedges,
// pyramids) are cut on their conforming split into tetrahedra (docs/surfaces.md).
SurfaceMesh isosurface(const TetMesh& mesh, const std::vector<float>& values, double value);

// A surface file by its extension: .vtp (VTK XML PolyData: its polygons,
// triangle strips; ascii, base64, appended, zlib), .stl (ascii or binary)
// and .obj (through Assimp). Polygons are fanned into triangles. Throws
// InputError naming the file on bad input.
SurfaceMesh readSurface(const std::string& path);

// ---- the rasteriser ------------------------------------------------------

// How a surface is drawn: one colour, an opacity (1: opaque, into the opaque
// layer; below 1: a fragment on every covered ray), headlight shading
// (Lambert with the light at the eye: ambient + diffuse |cos|, two-sided).
struct SurfaceStyle {
  std::array<float, 3> color{0.85f, 0.85f, 0.85f};  // linear RGB in [0, 1]
  float opacity = 1.0f;
  float ambient = 0.25f, diffuse = 0.75f;
};

struct StyledSurface {
  const SurfaceMesh* mesh;
  SurfaceStyle style;
};

// Rasterises surfaces for `camera` at width x height with the volume's rays
// (camera.hpp): a pixel is covered by a triangle exactly when its centre ray
// hits it (the corners snapped to the scan converter's 1/65536-pixel grid,
// the same tie rule on edges and corners, so a closed surface is hit exactly
// once per ray and two triangles sharing an edge neither miss nor share a
// pixel), at the exact distance along that ray. Opaque surfaces give each
// pixel the nearest hit (the first surface, then the first triangle, wins a
// tie); semi-transparent ones give every hit as a SurfaceFragment, in
// (pixel row, surface, triangle) order. Triangles crossing the near plane
// are clipped there. `threads` (0: defaultThreadCount()) split the rows; the
// result does not depend on them. Throws InputError for a bad style.
FrameGeometry rasterizeSurfaces(const std::vector<StyledSurface>& surfaces, const Camera& camera, int width,
                                int height, int threads = 0);

// A colour by name ("white", "red", "steel", ...: docs/surfaces.md) or as
// #rrggbb; throws InputError naming `what`.
std::array<float, 3> parseSurfaceColor(const std::string& text, const std::string& what);

}  // namespace tetvr
