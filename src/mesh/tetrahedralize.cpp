// Conforming tetrahedralization of mixed meshes, field selection and point
// merging. Every quadrilateral face is split along the diagonal through its
// smallest global node id, so the two cells sharing it split it the same way;
// a hexahedron (or wedge) becomes the cone from its smallest node over the
// faces that do not contain it, which uses exactly those diagonals.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <unordered_map>

#include "mesh/orientation.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {
namespace {

struct Tet4 {
  uint32_t v[4];
};

// Emits the two triangles of quad (a b c d) split through its smallest id.
template <class F>
void splitQuad(uint32_t a, uint32_t b, uint32_t c, uint32_t d, F&& tri) {
  uint32_t m = std::min(std::min(a, b), std::min(c, d));
  if (m == a || m == c) {
    tri(a, b, c);
    tri(a, c, d);
  } else {
    tri(b, c, d);
    tri(b, d, a);
  }
}

// Cone from the smallest vertex over every face that does not contain it.
template <class F>
void coneFromMin(const uint32_t* v, int nv, const std::vector<std::vector<int>>& faces, F&& emit) {
  uint32_t m = *std::min_element(v, v + nv);
  for (auto& f : faces) {
    bool has = false;
    for (int i : f) has |= v[i] == m;
    if (has) continue;
    auto tri = [&](uint32_t a, uint32_t b, uint32_t c) { emit(Tet4{{m, a, b, c}}); };
    if (f.size() == 3) tri(v[f[0]], v[f[1]], v[f[2]]);
    else splitQuad(v[f[0]], v[f[1]], v[f[2]], v[f[3]], tri);
  }
}

const std::vector<std::vector<int>> kHexFaces = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                 {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
const std::vector<std::vector<int>> kWedgeFaces = {{0, 1, 2}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}};

// A name as spelled loosely: lower case, without '_', '-' and spaces.
std::string looseName(const std::string& s) {
  std::string o;
  for (char c : s)
    if (c != '_' && c != '-' && c != ' ') o += char(std::tolower(static_cast<unsigned char>(c)));
  return o;
}

// The array of that exact name; or (`loose`) the one array whose name
// matches loosely (so "density" and "velocity_magnitude", the names of the
// old PLOT3D conversion, find VTK's "Density" and "VelocityMagnitude").
const DataArray* findArray(const std::vector<DataArray>& a, const std::string& name, bool loose = false) {
  for (auto& x : a)
    if (x.name == name) return &x;
  if (!loose) return nullptr;
  const DataArray* found = nullptr;
  for (auto& x : a)
    if (looseName(x.name) == looseName(name)) {
      if (found) return nullptr;  // ambiguous
      found = &x;
    }
  return found;
}

}  // namespace

TetMesh tetrahedralize(const UnstructuredGrid& g, const TetrahedralizeOptions& opt, TetrahedralizeReport* rep) {
  TetrahedralizeReport local;
  TetrahedralizeReport& r = rep ? *rep : local;
  r = TetrahedralizeReport{};
  auto fail = [&](const std::string& w) { throw InputError(g.source + ": " + w); };
  const size_t np = g.pointCount(), nc = g.cellCount();
  r.inputCells = nc;
  if (nc == 0) fail("the mesh has no cells: nothing to render");

  // --- the scalar field -------------------------------------------------------
  const DataArray* arr = nullptr;
  bool fromCells = false;
  if (!opt.field.empty()) {
    arr = findArray(g.pointData, opt.field);
    if (!arr && (arr = findArray(g.cellData, opt.field))) fromCells = true;
    if (!arr) arr = findArray(g.pointData, opt.field, true);
    if (!arr && (arr = findArray(g.cellData, opt.field, true))) fromCells = true;
    if (!arr) {
      std::string names;
      for (auto* set : {&g.pointData, &g.cellData})
        for (auto& a : *set) names += (names.empty() ? "" : ", ") + a.name;
      fail("no point or cell array named '" + opt.field + "' (available: " + (names.empty() ? "none" : names) + ")");
    }
  } else if (!g.pointData.empty()) {
    arr = &g.pointData.front();
  } else if (!g.cellData.empty()) {
    arr = &g.cellData.front();
    fromCells = true;
  }
  std::vector<double> scalar(np, 0.0);
  std::vector<double> cellValue;  // cell data rendered as it is (piecewise constant)
  if (arr) {
    r.field = arr->name;
    r.fieldIsMagnitude = arr->components > 1;
    r.fieldFromCells = fromCells;
    auto value = [&](size_t t) {
      if (arr->components == 1) return arr->values[t];
      double s = 0;
      for (int c = 0; c < arr->components; ++c) s += arr->values[t * size_t(arr->components) + size_t(c)] *
                                                   arr->values[t * size_t(arr->components) + size_t(c)];
      return std::sqrt(s);
    };
    for (size_t t = 0; t < arr->tuples(); ++t)
      if (!std::isfinite(value(t)))
        fail(std::string(fromCells ? "cell" : "point") + " array '" + arr->name + "' has a non-finite value at tuple " +
             std::to_string(t));
    if (!fromCells) {
      for (size_t i = 0; i < np; ++i) scalar[i] = value(i);
    } else if (!opt.cellToPoint) {
      cellValue.resize(nc);
      for (size_t c = 0; c < nc; ++c) cellValue[c] = value(c);
    } else {
      r.cellToPoint = true;
      std::vector<uint32_t> count(np, 0);
      for (size_t c = 0; c < nc; ++c)
        for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) {
          scalar[size_t(g.connectivity[size_t(k)])] += value(c);
          ++count[size_t(g.connectivity[size_t(k)])];
        }
      for (size_t i = 0; i < np; ++i)
        if (count[i]) scalar[i] /= count[i];
    }
  } else {
    r.field = "(none: constant 0)";
  }

  // --- nodes, optionally merging coincident points -----------------------------
  TetMesh m;
  m.field = r.field;
  std::vector<uint32_t> remap(np);
  if (np > 0xfffffff0u) fail("more than 2^32 points are not supported");
  if (opt.mergePoints) {
    struct Key {
      uint32_t x, y, z;
      bool operator==(const Key&) const = default;
    };
    struct Hash {
      size_t operator()(const Key& k) const {
        return (size_t(k.x) * 0x9E3779B97F4A7C15ull) ^ (size_t(k.y) * 0xC2B2AE3D27D4EB4Full) ^ (size_t(k.z) * 0x165667B19E3779F9ull);
      }
    };
    auto bits = [](float f) {
      if (f == 0.0f) f = 0.0f;  // +0 and -0 coincide
      uint32_t u;
      std::memcpy(&u, &f, 4);
      return u;
    };
    std::unordered_map<Key, uint32_t, Hash> seen;
    seen.reserve(np);
    std::vector<uint32_t> counts;
    for (size_t i = 0; i < np; ++i) {
      Node n{float(g.points[3 * i]), float(g.points[3 * i + 1]), float(g.points[3 * i + 2]), 0.0f};
      auto [it, fresh] = seen.try_emplace(Key{bits(n.x), bits(n.y), bits(n.z)}, uint32_t(m.nodes.size()));
      if (fresh) {
        m.nodes.push_back(n);
        counts.push_back(0);
      }
      remap[i] = it->second;
      m.nodes[it->second].s += float(scalar[i]);
      ++counts[it->second];
    }
    for (size_t i = 0; i < m.nodes.size(); ++i) m.nodes[i].s /= float(counts[i]);
    r.mergedPoints = np - m.nodes.size();
  } else {
    m.nodes.resize(np);
    for (size_t i = 0; i < np; ++i) {
      m.nodes[i] = {float(g.points[3 * i]), float(g.points[3 * i + 1]), float(g.points[3 * i + 2]), float(scalar[i])};
      remap[i] = uint32_t(i);
    }
  }

  // --- cells -------------------------------------------------------------------
  size_t parent = 0;  // the input cell being split
  auto emit = [&](Tet4 t, bool inputTet) {
    Cell cell{{t.v[0], t.v[1], t.v[2], t.v[3]}};
    switch (mesh::orient(m.nodes.data(), cell)) {
      case mesh::Orientation::ZeroVolume: ++r.zeroVolume; return;
      case mesh::Orientation::Inverted: r.inverted += inputTet; break;
      case mesh::Orientation::Positive: break;
    }
    m.cells.push_back(cell);
    // Each tetrahedron of a split cell carries its cell's value.
    if (!cellValue.empty()) m.cellScalars.push_back(float(cellValue[parent]));
  };
  m.cells.reserve(nc);
  uint32_t v[8];
  for (size_t c = 0; c < nc; ++c) {
    parent = c;
    int type = g.types[c];
    ++r.cellTypes[type];
    const int64_t* ids = g.connectivity.data() + g.offsets[c];
    int64_t n = g.offsets[c + 1] - g.offsets[c];
    auto need = [&](int k) {
      if (n < k)
        fail("cell " + std::to_string(c) + " (" + cellTypeName(type) + ") has " + std::to_string(n) +
             " points, needs " + std::to_string(k));
      for (int i = 0; i < k; ++i) v[i] = remap[size_t(ids[i])];
    };
    auto tet = [&](Tet4 t) { emit(t, false); };
    switch (type) {
      case 10:
      case 24:
        need(4);
        emit(Tet4{{v[0], v[1], v[2], v[3]}}, true);
        break;
      case 12:
      case 25:
      case 29:
        need(8);
        coneFromMin(v, 8, kHexFaces, tet);
        break;
      case 11: {
        need(8);
        uint32_t h[8] = {v[0], v[1], v[3], v[2], v[4], v[5], v[7], v[6]};
        coneFromMin(h, 8, kHexFaces, tet);
        break;
      }
      case 13:
      case 26:
        need(6);
        coneFromMin(v, 6, kWedgeFaces, tet);
        break;
      case 14:
      case 27:
        need(5);
        splitQuad(v[0], v[1], v[2], v[3], [&](uint32_t a, uint32_t b, uint32_t cc) { tet(Tet4{{a, b, cc, v[4]}}); });
        break;
      default:
        ++r.lowerDimensional;
    }
  }
  r.tets = m.cells.size();
  if (m.cells.empty()) fail("no 3D cells with non-zero volume: nothing to render");
  m.scalarMin = 1e300;
  m.scalarMax = -1e300;
  auto extend = [&](float s) {
    m.scalarMin = std::min(m.scalarMin, double(s));
    m.scalarMax = std::max(m.scalarMax, double(s));
  };
  if (!m.cellScalars.empty()) {
    for (float s : m.cellScalars) extend(s);
  } else {
    for (auto& cell : m.cells)
      for (uint32_t i : cell.v) extend(m.nodes[i].s);
  }
  return m;
}

}  // namespace tetvr
