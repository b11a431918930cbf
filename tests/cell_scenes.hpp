// Test scenes of native cells (VTK hexahedra, voxels, wedges, pyramids, and
// hybrids with tetrahedra), each a conforming UnstructuredGrid with the
// smooth non-linear point array "field" and the cell array "cellfield" (the
// field at the cell's node average). Sizes stay at a few hundred cells so a
// float64 reference image takes seconds. Flat variants (curved = false) have
// planar faces and dyadic coordinates (exact in float); curved ones are
// warped by a smooth non-affine map, so four-node faces are genuine bilinear
// patches. No test framework here: any test or check may include it.
#pragma once
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "tetvr/mesh.hpp"

namespace tetvr::test {

// The point field every scene carries.
inline double cellSceneField(Vec3 p) {
  return std::sin(2.1 * p.x + 0.4) * std::cos(1.7 * p.y - 0.3) + 0.8 * p.z * p.z + 0.5 * p.x * p.y * p.z + 0.3 * p.z;
}

// A smooth non-affine warp, amp ~ 0.1 of the unit box (the cells stay valid).
inline Vec3 cellSceneWarp(Vec3 p, double amp) {
  return {p.x + amp * std::sin(M_PI * p.y + 0.2) * std::cos(0.5 * M_PI * p.z),
          p.y + amp * std::sin(M_PI * p.z + 0.5) * std::cos(0.5 * M_PI * p.x),
          p.z + amp * std::sin(M_PI * p.x - 0.3) * std::cos(0.5 * M_PI * p.y)};
}

// Assembles a grid cell by cell, then adds "field" and "cellfield".
struct CellSceneBuilder {
  UnstructuredGrid g;
  int64_t point(Vec3 p) {
    g.points.insert(g.points.end(), {p.x, p.y, p.z});
    return int64_t(g.pointCount()) - 1;
  }
  void cell(int type, std::initializer_list<int64_t> ids) {
    g.types.push_back(uint8_t(type));
    g.connectivity.insert(g.connectivity.end(), ids);
    g.offsets.push_back(int64_t(g.connectivity.size()));
  }
  UnstructuredGrid finish(const std::string& name) {
    g.source = name;
    DataArray f{"field", 1, {}}, cf{"cellfield", 1, {}};
    for (size_t i = 0; i < g.pointCount(); ++i) f.values.push_back(cellSceneField(g.point(i)));
    for (size_t c = 0; c < g.cellCount(); ++c) {
      Vec3 m;
      for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) m = m + g.point(size_t(g.connectivity[size_t(k)]));
      cf.values.push_back(cellSceneField((1.0 / double(g.offsets[c + 1] - g.offsets[c])) * m));
    }
    g.pointData = {f};
    g.cellData = {cf};
    return g;
  }
};

// Hexahedra on an (n+1)^3 lattice given by pos(i, j, k).
template <class Pos>
UnstructuredGrid latticeHexGrid(int n, Pos pos, const std::string& name, int type = 12) {
  CellSceneBuilder b;
  auto id = [n](int i, int j, int k) { return int64_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) b.point(pos(i, j, k));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        if (type == 11)  // the voxel's order: x fastest, then y, then z
          b.cell(11, {id(i, j, k), id(i + 1, j, k), id(i, j + 1, k), id(i + 1, j + 1, k), id(i, j, k + 1),
                      id(i + 1, j, k + 1), id(i, j + 1, k + 1), id(i + 1, j + 1, k + 1)});
        else
          b.cell(12, {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                      id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
      }
  return b.finish(name);
}

// Parallelepipeds: a sheared lattice (dyadic, exact in float), n^3 cells.
inline UnstructuredGrid shearedHexGrid(int n = 5) {
  const Vec3 a(0.25, 0, 0), b(0.0625, 0.25, 0), c(0.125, 0.0625, 0.25), o = (-0.5 * n) * (a + b + c);
  return latticeHexGrid(n, [&](int i, int j, int k) { return o + double(i) * a + double(j) * b + double(k) * c; },
                        "sheared_hex_grid");
}

// Axis-aligned voxels (VTK_VOXEL, its own node order), anisotropic spacing.
inline UnstructuredGrid voxelGrid(int n = 4) {
  return latticeHexGrid(
      n, [&](int i, int j, int k) { return Vec3(-0.5 + 0.25 * i, -0.375 + 0.1875 * j, -0.25 + 0.125 * k); },
      "voxel_grid", 11);
}

// Curved hexahedra: the unit lattice warped, non-planar bilinear faces.
inline UnstructuredGrid curvedHexGrid(int n = 5, double amp = 0.09) {
  return latticeHexGrid(
      n, [&](int i, int j, int k) { return cellSceneWarp(Vec3(-0.5 + double(i) / n, -0.5 + double(j) / n, -0.5 + double(k) / n), amp); },
      "curved_hex_grid");
}

// Wedges: an n x n quad grid cut into triangles, extruded through `layers`
// layers. VTK's order: (0,1,2) the base, its right-hand normal pointing away
// from (3,4,5).
inline UnstructuredGrid wedgeLayer(int n = 4, int layers = 3, bool curved = true) {
  CellSceneBuilder b;
  const double amp = curved ? 0.08 : 0.0;
  auto id = [&](int i, int j, int k) { return int64_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= layers; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        b.point(cellSceneWarp(Vec3(-0.5 + double(i) / n, -0.5 + double(j) / n, -0.375 + 0.25 * k), amp));
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        // Counter-clockwise from +z: (A, B, C); the base is (A, C, B).
        const int tri[2][3][2] = {{{i, j}, {i + 1, j}, {i + 1, j + 1}}, {{i, j}, {i + 1, j + 1}, {i, j + 1}}};
        for (auto& t : tri) {
          const int64_t A = id(t[0][0], t[0][1], k), B = id(t[1][0], t[1][1], k), C = id(t[2][0], t[2][1], k);
          const int64_t up = id(0, 0, k + 1) - id(0, 0, k);
          b.cell(13, {A, C, B, A + up, C + up, B + up});
        }
      }
  return b.finish(curved ? "curved_wedge_layer" : "wedge_layer");
}

// Orders a four-node face so that its right-hand normal points toward `toward`.
inline void orientQuadToward(const UnstructuredGrid& g, int64_t q[4], Vec3 toward) {
  const Vec3 p0 = g.point(size_t(q[0])), p1 = g.point(size_t(q[1])), p2 = g.point(size_t(q[2])),
             p3 = g.point(size_t(q[3]));
  const Vec3 n = cross(p2 - p0, p3 - p1), m = 0.25 * (p0 + p1 + p2 + p3);
  if (dot(n, toward - m) < 0) std::swap(q[1], q[3]);
}

// Pyramids: each cell of an n x n x m lattice cut into six pyramids, one on
// each face, their apex at the cell's centre. Neighbouring cells' pyramids
// share the four-node faces; base normals point toward the apex (VTK).
inline UnstructuredGrid pyramidLayer(int n = 4, int m = 2, bool curved = true) {
  CellSceneBuilder b;
  const double amp = curved ? 0.08 : 0.0;
  auto lat = [&](double i, double j, double k) {
    return cellSceneWarp(Vec3(-0.5 + i / n, -0.5 + j / n, -0.25 + 0.25 * k), amp);
  };
  auto id = [&](int i, int j, int k) { return int64_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= m; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) b.point(lat(i, j, k));
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int64_t c = b.point(lat(i + 0.5, j + 0.5, k + 0.5));
        const int64_t h[8] = {id(i, j, k),         id(i + 1, j, k),         id(i + 1, j + 1, k),
                              id(i, j + 1, k),     id(i, j, k + 1),         id(i + 1, j, k + 1),
                              id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        static const int hexFaces[6][4] = {{0, 4, 7, 3}, {1, 2, 6, 5}, {0, 1, 5, 4},
                                           {3, 7, 6, 2}, {0, 3, 2, 1}, {4, 5, 6, 7}};
        for (auto& f : hexFaces) {
          int64_t q[4] = {h[f[0]], h[f[1]], h[f[2]], h[f[3]]};
          orientQuadToward(b.g, q, b.g.point(size_t(c)));
          b.cell(14, {q[0], q[1], q[2], q[3], c});
        }
      }
  return b.finish(curved ? "curved_pyramid_layer" : "pyramid_layer");
}

// Hexahedra, pyramids and tetrahedra sharing faces: an n x n x 2 hex slab;
// on each top quad a pyramid (apex above the quad's centre); between two
// pyramids over neighbouring quads the tetrahedron on their shared edge and
// apexes; at each interior top vertex an upside-down pyramid whose base is
// the four apexes around it. Not convex at the rim.
inline UnstructuredGrid hybridMesh(int n = 4, bool curved = true) {
  CellSceneBuilder b;
  const double amp = curved ? 0.07 : 0.0, cap = 0.25;
  auto id = [&](int i, int j, int k) { return int64_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= 2; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        b.point(cellSceneWarp(Vec3(-0.5 + double(i) / n, -0.5 + double(j) / n, -0.375 + 0.25 * k), amp));
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        b.cell(12, {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                    id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  std::vector<int64_t> apex(size_t(n) * size_t(n));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Vec3 top(-0.5 + (i + 0.5) / n, -0.5 + (j + 0.5) / n, 0.125 + cap);
      const int64_t a = apex[size_t(j * n + i)] = b.point(cellSceneWarp(top, amp));
      int64_t q[4] = {id(i, j, 2), id(i + 1, j, 2), id(i + 1, j + 1, 2), id(i, j + 1, 2)};
      orientQuadToward(b.g, q, b.g.point(size_t(a)));
      b.cell(14, {q[0], q[1], q[2], q[3], a});
    }
  auto tet = [&](int64_t p, int64_t q, int64_t r, int64_t s) {
    const Vec3 P = b.g.point(size_t(p));
    if (dot(cross(b.g.point(size_t(q)) - P, b.g.point(size_t(r)) - P), b.g.point(size_t(s)) - P) < 0) std::swap(q, r);
    b.cell(10, {p, q, r, s});
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (i + 1 < n) tet(id(i + 1, j, 2), id(i + 1, j + 1, 2), apex[size_t(j * n + i)], apex[size_t(j * n + i + 1)]);
      if (j + 1 < n) tet(id(i, j + 1, 2), id(i + 1, j + 1, 2), apex[size_t(j * n + i)], apex[size_t((j + 1) * n + i)]);
    }
  for (int j = 1; j < n; ++j)
    for (int i = 1; i < n; ++i) {
      const int64_t v = id(i, j, 2);
      int64_t q[4] = {apex[size_t((j - 1) * n + i - 1)], apex[size_t((j - 1) * n + i)], apex[size_t(j * n + i)],
                      apex[size_t(j * n + i - 1)]};
      orientQuadToward(b.g, q, b.g.point(size_t(v)));
      b.cell(14, {q[0], q[1], q[2], q[3], v});
    }
  return b.finish(curved ? "curved_hybrid_mesh" : "hybrid_mesh");
}

// Cuts every hexahedron and voxel into 8 hexahedra carrying its own field:
// the new points are the parent's map at the half coordinates (edge
// midpoints, face and cell centres: averages of the parent's corners) and
// every point array is interpolated the same way, so each child's trilinear
// map and field are the parent's restricted (the image must not change).
// Points on shared edges and faces are made once (keyed by their corners),
// so a grid of hexahedra stays conforming. Other cells are kept as they are
// (a hexahedron's face shared with one becomes a T-junction: the same
// surface, but not conforming). Cell arrays are copied to the children.
inline UnstructuredGrid subdivideHexes(const UnstructuredGrid& g) {
  UnstructuredGrid out;
  out.source = g.source + "_subdivided";
  out.points = g.points;
  out.pointData = g.pointData;
  out.cellData = g.cellData;
  for (auto& a : out.cellData) a.values.clear();
  std::map<std::vector<int64_t>, int64_t> made;
  auto average = [&](std::vector<int64_t> ids) {
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    if (ids.size() == 1) return ids[0];
    auto it = made.find(ids);
    if (it != made.end()) return it->second;
    const double w = 1.0 / double(ids.size());
    for (int k = 0; k < 3; ++k) {
      double sum = 0;
      for (int64_t i : ids) sum += g.points[size_t(3 * i + k)];
      out.points.push_back(w * sum);
    }
    for (size_t a = 0; a < g.pointData.size(); ++a) {
      const int nc = g.pointData[a].components;
      for (int k = 0; k < nc; ++k) {
        double sum = 0;
        for (int64_t i : ids) sum += g.pointData[a].values[size_t(i * nc + k)];
        out.pointData[a].values.push_back(w * sum);
      }
    }
    return made[ids] = int64_t(out.pointCount()) - 1;
  };
  auto copyCellData = [&](size_t c) {
    for (size_t a = 0; a < g.cellData.size(); ++a) {
      const int nc = g.cellData[a].components;
      for (int k = 0; k < nc; ++k) out.cellData[a].values.push_back(g.cellData[a].values[c * size_t(nc) + size_t(k)]);
    }
  };
  auto emit = [&](int type, const std::vector<int64_t>& ids) {
    out.types.push_back(uint8_t(type));
    out.connectivity.insert(out.connectivity.end(), ids.begin(), ids.end());
    out.offsets.push_back(int64_t(out.connectivity.size()));
  };
  static const int hexCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (size_t c = 0; c < g.cellCount(); ++c) {
    const int64_t* ids = &g.connectivity[size_t(g.offsets[c])];
    const int type = g.types[c];
    if (type != 11 && type != 12) {
      emit(type, std::vector<int64_t>(ids, ids + (g.offsets[c + 1] - g.offsets[c])));
      copyCellData(c);
      continue;
    }
    // Corner (a, b, c) in {0,1}^3 of the parent, in either node order.
    auto corner = [&](int a, int bb, int cc) {
      if (type == 11) return ids[a + 2 * bb + 4 * cc];
      for (int k = 0; k < 8; ++k)
        if (hexCorner[k][0] == a && hexCorner[k][1] == bb && hexCorner[k][2] == cc) return ids[k];
      return int64_t(-1);
    };
    // Lattice point (i, j, k) in {0,1,2}^3: the average of the corners it lies between.
    auto lattice = [&](int i, int j, int k) {
      std::vector<int64_t> cs;
      for (int a = 0; a < 2; ++a)
        for (int bb = 0; bb < 2; ++bb)
          for (int cc = 0; cc < 2; ++cc)
            if ((i == 1 || 2 * a == i) && (j == 1 || 2 * bb == j) && (k == 1 || 2 * cc == k)) cs.push_back(corner(a, bb, cc));
      return average(cs);
    };
    for (int cc = 0; cc < 2; ++cc)
      for (int bb = 0; bb < 2; ++bb)
        for (int a = 0; a < 2; ++a) {
          std::vector<int64_t> child;
          for (auto& h : hexCorner) child.push_back(lattice(a + h[0], bb + h[1], cc + h[2]));
          emit(12, child);
          copyCellData(c);
        }
  }
  return out;
}

// The bounds of a grid's points (for view presets).
inline Bounds gridBounds(const UnstructuredGrid& g) {
  Bounds b;
  for (size_t i = 0; i < g.pointCount(); ++i) b.extend(g.point(i));
  return b;
}

}  // namespace tetvr::test
