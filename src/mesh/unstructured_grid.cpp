// Validation of what a reader produced, and reader dispatch by extension.
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <cmath>
#include <cstdio>

#include "tetvr/mesh.hpp"

namespace tetvr {

const char* cellTypeName(int type) {
  switch (type) {
    case 1: return "vertex";
    case 2: return "poly-vertex";
    case 3: return "line";
    case 4: return "poly-line";
    case 5: return "triangle";
    case 6: return "triangle-strip";
    case 7: return "polygon";
    case 8: return "pixel";
    case 9: return "quad";
    case 10: return "tetra";
    case 11: return "voxel";
    case 12: return "hexahedron";
    case 13: return "wedge";
    case 14: return "pyramid";
    case 21: return "quadratic-edge";
    case 22: return "quadratic-triangle";
    case 23: return "quadratic-quad";
    case 24: return "quadratic-tetra";
    case 25: return "quadratic-hexahedron";
    case 26: return "quadratic-wedge";
    case 27: return "quadratic-pyramid";
    case 29: return "triquadratic-hexahedron";
    default: return nullptr;
  }
}

void UnstructuredGrid::validate() const {
  auto fail = [&](const std::string& w) { throw InputError(source + ": " + w); };
  if (points.size() % 3) fail("point array length is not a multiple of 3");
  if (offsets.size() != types.size() + 1)
    fail("cell count mismatch: " + std::to_string(types.size()) + " cell types for " +
         std::to_string(offsets.size() - 1) + " cells");
  size_t np = pointCount();
  for (size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i]))
      fail("point " + std::to_string(i / 3) + " has a non-finite coordinate (" + std::to_string(points[i]) + ")");
    if (std::fabs(points[i]) > 3.4028234663852886e38)  // stored in float by the renderer
      {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", points[i]);
      fail("point " + std::to_string(i / 3) + " has a coordinate beyond float range (" + buf + ")");
    }
  }
  for (size_t c = 0; c < types.size(); ++c) {
    if (offsets[c] < 0 || offsets[c + 1] < offsets[c] || size_t(offsets[c + 1]) > connectivity.size())
      fail("cell " + std::to_string(c) + " has bad connectivity offsets");
    if (!cellTypeName(types[c]))
      fail("cell " + std::to_string(c) + " has unknown cell type " + std::to_string(int(types[c])));
    for (int64_t k = offsets[c]; k < offsets[c + 1]; ++k)
      if (connectivity[size_t(k)] < 0 || size_t(connectivity[size_t(k)]) >= np)
        fail("cell " + std::to_string(c) + " uses point index " + std::to_string(connectivity[size_t(k)]) +
             ", out of range [0, " + std::to_string(np) + ")");
  }
  for (auto* set : {&pointData, &cellData}) {
    size_t want = set == &pointData ? np : types.size();
    for (auto& a : *set)
      if (a.tuples() != want || a.values.size() % size_t(a.components))
        fail(std::string(set == &pointData ? "point" : "cell") + " array '" + a.name + "' has " +
             std::to_string(a.tuples()) + " tuples, expected " + std::to_string(want));
  }
}

UnstructuredGrid readMesh(const std::string& path) {
  // What the path is, before its name is trusted: a folder, a FIFO or a
  // device is not a mesh file (a FIFO would block a reader forever).
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(path + ": cannot open (" + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw InputError(path + ": is a directory, not a mesh file");
  if (!S_ISREG(st.st_mode)) throw InputError(path + ": not a regular file (a device or a FIFO), not a mesh file");
  auto ext = path.substr(path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.'));
  for (auto& c : ext) c = char(std::tolower(c));
  if (ext == ".vtk") return readVtkLegacy(path);
  if (ext == ".vtu") return readVtu(path);
  if (ext == ".pvtu") return readPvtu(path);
  if (ext == ".off") return readOff(path);
  if (isPlot3dPath(path)) return readPlot3d(path, "");
  throw InputError(path + ": unknown mesh format '" + ext +
                   "' (expected .vtk, .vtu, .pvtu, .off or a PLOT3D grid: .xyz, .x, .g, .bin, .p3d)");
}

TetMesh loadTetMesh(const std::string& path, const TetrahedralizeOptions& options, TetrahedralizeReport* report) {
  return tetrahedralize(readMesh(path), options, report);
}

void nativeSlots(int type, const int64_t* v, int64_t count, int64_t out[8], const std::string& where) {
  auto need = [&](int64_t k) {
    if (count < k)
      throw InputError(where + " (" + cellTypeName(type) + ") has " + std::to_string(count) + " points, needs " +
                       std::to_string(k));
  };
  switch (type) {
    case 12: need(8); for (int k = 0; k < 8; ++k) out[k] = v[k]; return;
    case 11: {
      need(8);
      static constexpr int kVoxel[8] = {0, 1, 3, 2, 4, 5, 7, 6};
      for (int k = 0; k < 8; ++k) out[k] = v[kVoxel[k]];
      return;
    }
    case 13: {
      need(6);
      const int64_t s[8] = {v[0], v[1], v[2], v[2], v[3], v[4], v[5], v[5]};
      for (int k = 0; k < 8; ++k) out[k] = s[k];
      return;
    }
    case 14: {
      need(5);
      const int64_t s[8] = {v[0], v[1], v[2], v[3], v[4], v[4], v[4], v[4]};
      for (int k = 0; k < 8; ++k) out[k] = s[k];
      return;
    }
    default: throw InputError(where + ": cell type " + std::to_string(type) + " (" + cellTypeName(type) + ") is not a native cell");
  }
}

Bounds TetMesh::bounds() const {
  Bounds b;
  for (auto& n : nodes) b.extend(Vec3(n.x, n.y, n.z));
  return b;
}

MeshPart viewAsPart(const TetMesh& m) {
  MeshPart p;
  if (!m.cells.empty()) {
    p.points = ArrayView::of(&m.nodes[0].x, m.nodes.size(), 3, sizeof(Node));
    if (m.mixed()) {
      // The eight slots of each cell, contiguous for the view.
      auto& slots = m.slotCache;
      slots.resize(m.cells.size() * 8);
      for (size_t c = 0; c < m.cells.size(); ++c)
        for (int k = 0; k < 4; ++k) slots[8 * c + size_t(k)] = m.cells[c].v[k], slots[8 * c + 4 + size_t(k)] = m.cellTail[c].v[k];
      p.cells = ArrayView::of(slots.data(), m.cells.size(), 8);
      p.cellTypes = ArrayView::of(m.cellTypes.data(), m.cellTypes.size(), 1);
    } else {
      p.tets = ArrayView::of(&m.cells[0].v[0], m.cells.size(), 4, sizeof(Cell));
    }
    if (m.cellScalars.empty()) p.pointScalars = ArrayView::of(&m.nodes[0].s, m.nodes.size(), 1, sizeof(Node));
  }
  if (!m.cellScalars.empty()) p.cellScalars = ArrayView::of<float>(m.cellScalars);
  p.order = NodeOrder::PointIndex;
  p.field = m.field;
  return p;
}

void appendMesh(TetMesh& into, const TetMesh& piece) {
  const uint32_t base = uint32_t(into.nodes.size());
  into.nodes.insert(into.nodes.end(), piece.nodes.begin(), piece.nodes.end());
  const size_t before = into.cells.size();
  into.cells.reserve(into.cells.size() + piece.cells.size());
  for (Cell c : piece.cells) {
    for (auto& v : c.v) v += base;
    into.cells.push_back(c);
  }
  if (piece.mixed() || into.mixed()) {
    if (!into.mixed()) into.cellTypes.assign(before, 10), into.cellTail.assign(before, CellTail{});
    for (size_t c = 0; c < piece.cells.size(); ++c) {
      into.cellTypes.push_back(piece.mixed() ? piece.cellTypes[c] : uint8_t(10));
      CellTail t = piece.mixed() ? piece.cellTail[c] : CellTail{};
      if (!piece.isTet(c))
        for (auto& v : t.v) v += base;
      into.cellTail.push_back(t);
    }
  }
  into.cellScalars.insert(into.cellScalars.end(), piece.cellScalars.begin(), piece.cellScalars.end());
  into.field = piece.field;
}

}  // namespace tetvr
