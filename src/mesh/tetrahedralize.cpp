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
#include "mesh/split_cells.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {
namespace {

using mesh::Tet4;
using mesh::splitNative;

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
      default: break;
    }
    m.cells.push_back(cell);
    if (!m.cellTypes.empty()) {
      m.cellTypes.push_back(10);
      m.cellTail.push_back({});
    }
    // Each tetrahedron of a split cell carries its cell's value.
    if (!cellValue.empty()) m.cellScalars.push_back(float(cellValue[parent]));
  };
  auto tet = [&](Tet4 t) { emit(t, false); };
  // A native cell kept as it is (eight slots), or split when it folds over itself.
  auto native = [&](int type, uint32_t slot[8]) {
    switch (mesh::orientNative(m.nodes.data(), type, slot)) {
      case mesh::Orientation::ZeroVolume: ++r.zeroVolume; return;
      case mesh::Orientation::Inverted: ++r.inverted; break;
      case mesh::Orientation::SelfIntersecting: ++r.selfIntersecting; splitNative(slot, tet); return;
      case mesh::Orientation::Positive: break;
    }
    if (m.cellTypes.empty()) {  // the first native cell: the tetrahedra so far get their type
      m.cellTypes.assign(m.cells.size(), 10);
      m.cellTail.assign(m.cells.size(), CellTail{});
    }
    m.cells.push_back(Cell{{slot[0], slot[1], slot[2], slot[3]}});
    m.cellTail.push_back(CellTail{{slot[4], slot[5], slot[6], slot[7]}});
    m.cellTypes.push_back(uint8_t(type));
    ++r.nativeCells;
    if (!cellValue.empty()) m.cellScalars.push_back(float(cellValue[parent]));
  };
  m.cells.reserve(nc);
  for (size_t c = 0; c < nc; ++c) {
    parent = c;
    const int type = g.types[c];
    ++r.cellTypes[type];
    const int64_t* ids = g.connectivity.data() + g.offsets[c];
    const int64_t n = g.offsets[c + 1] - g.offsets[c];
    const std::string where = "cell " + std::to_string(c);
    // Linear cells must list exactly their nodes; quadratic ones at least
    // their corners (only the corners are used).
    auto need = [&](int k, bool exact) {
      if (exact ? n != k : n < k)
        fail(where + " (" + cellTypeName(type) + ") has " + std::to_string(n) + " points, needs " +
             std::to_string(k));
    };
    if (type == 10 || type == 24) {
      need(4, type == 10);
      emit(Tet4{{remap[size_t(ids[0])], remap[size_t(ids[1])], remap[size_t(ids[2])], remap[size_t(ids[3])]}}, true);
      continue;
    }
    // The linear cell of a quadratic one: its corners.
    const int linear = type == 25 || type == 29 ? 12 : type == 26 ? 13 : type == 27 ? 14 : type;
    if (!isNativeType(linear)) {
      ++r.lowerDimensional;
      continue;
    }
    const int corners = linear == 13 ? 6 : linear == 14 ? 5 : 8;
    need(corners, linear == type);
    int64_t s8[8];
    nativeSlots(linear, ids, corners, s8, g.source + ": " + where);
    uint32_t slot[8];
    for (int k = 0; k < 8; ++k) slot[k] = remap[size_t(s8[k])];
    if (opt.splitCells) {
      splitNative(slot, tet);
    } else {
      native(linear, slot);
    }
  }
  r.tets = m.cells.size() - r.nativeCells;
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
    for (size_t c = 0; c < m.cells.size(); ++c) {
      uint32_t v[8];
      const int k = m.cellNodes(c, v);
      for (int i = 0; i < k; ++i) extend(m.nodes[v[i]].s);
    }
  }
  return m;
}

}  // namespace tetvr
