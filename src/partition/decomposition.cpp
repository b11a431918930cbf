#include "partition/decomposition.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <numeric>

#include "mesh/orientation.hpp"
#include "mesh/split_cells.hpp"

namespace tetvr::partition {
namespace {

// What travels for a node and for a cell. (A cell's global id is not sent:
// the receiver knows every rank's count and which of a source's cells it gets.)
struct NodeRecord {
  float x, y, z, s;
  uint64_t id;  // global id or point index (unused for coordinate order)
};
struct CellRecord {
  uint32_t v[8];  // into the source's node records for this destination (a tetrahedron: the first 4)
  float s;        // cell value (cell data)
  uint32_t type;  // VTK type
};
static_assert(sizeof(NodeRecord) == 24 && sizeof(CellRecord) == 40, "records go on the wire");

template <class T>
std::vector<std::byte> asBytes(const std::vector<T>& v) {
  std::vector<std::byte> b(v.size() * sizeof(T));
  if (!b.empty()) std::memcpy(b.data(), v.data(), b.size());
  return b;
}
template <class T>
std::vector<T> fromBytes(const std::vector<std::byte>& b) {
  std::vector<T> v(b.size() / sizeof(T));
  if (!v.empty()) std::memcpy(v.data(), b.data(), v.size() * sizeof(T));
  return v;
}

// An order-preserving unsigned image of a float (-0 and +0 coincide).
uint32_t orderedBits(float f) {
  if (f == 0.0f) f = 0.0f;
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

bool fitsFloat(double v) { return std::isfinite(v) && std::fabs(v) <= double(FLT_MAX); }

// Sends per-destination byte buffers, or keeps them when nothing moves.
std::vector<std::byte> exchange(std::vector<std::vector<std::byte>>& out, bool moved, Transport& t,
                                std::vector<size_t>* sizes) {
  if (!moved) {
    std::vector<std::byte> in = std::move(out[size_t(t.rank())]);
    if (sizes) {
      sizes->assign(size_t(t.size()), 0);
      (*sizes)[size_t(t.rank())] = in.size();
    }
    return in;
  }
  return t.allToAll(out, sizes);
}

}  // namespace

Assembled assemble(const MeshPart& part, Distribution distribution, Transport& t) {
  const int P = t.size(), me = t.rank();
  const std::string who = !part.source.empty() ? part.source : P > 1 ? "rank " + std::to_string(me) : "mesh";
  NodeOrder order = part.order == NodeOrder::Auto
                        ? (part.globalNodeIds.empty() ? NodeOrder::Coordinates : NodeOrder::GlobalIds)
                        : part.order;
  const bool mixedIn = !part.cells.empty() || !part.cellTypes.empty();
  const ArrayView& conn = mixedIn ? part.cells : part.tets;
  const size_t np = part.points.count, nc = conn.count;
  bool cellData = !part.cellScalars.empty();
  Assembled out;
  std::vector<Node> nodes(np);
  struct Slots {
    uint32_t v[8];
    uint8_t type;
  };
  std::vector<Slots> cells;
  std::vector<uint32_t> kept;  // the part's cell index of each kept cell
  allOrFail(t, [&] {
    auto fail = [&](const std::string& w) { throw InputError(who + ": " + w); };
    if (np && (!part.points.data || part.points.components != 3)) fail("points need 3 components (x, y, z)");
    if (mixedIn) {
      if (!part.tets.empty()) fail("give tetrahedra or mixed cells (cells and cell types), not both");
      if (nc && (!part.cells.data || part.cells.components != 8)) fail("mixed cells need 8 point indices each");
      if (part.cellTypes.count != nc || (nc && part.cellTypes.components != 1))
        fail("cell types: " + std::to_string(part.cellTypes.count) + " types for " + std::to_string(nc) + " cells");
    } else if (nc && (!part.tets.data || part.tets.components != 4)) {
      fail("tetrahedra need 4 point indices each");
    }
    if (np > 0xfffffff0u || nc > 0xfffffff0u) fail("more than 2^32 points or cells on one rank are not supported");
    if (cellData && !part.pointScalars.empty()) fail("give point scalars or cell scalars, not both");
    const ArrayView& sv = cellData ? part.cellScalars : part.pointScalars;
    if (!sv.empty() && sv.components != 1) fail("scalars need 1 component");
    if (!sv.empty() && sv.count != (cellData ? nc : np))
      fail(std::string(cellData ? "cell" : "point") + " scalars: " + std::to_string(sv.count) + " values for " +
           std::to_string(cellData ? nc : np) + (cellData ? " cells" : " points"));
    if (order == NodeOrder::GlobalIds && (part.globalNodeIds.count != np || part.globalNodeIds.components != 1))
      fail("global node ids: " + std::to_string(part.globalNodeIds.count) + " ids for " + std::to_string(np) +
           " points");
    for (size_t i = 0; i < np; ++i) {
      double p[3] = {part.points.at(i, 0), part.points.at(i, 1), part.points.at(i, 2)};
      for (double c : p)
        if (!fitsFloat(c)) fail("point " + std::to_string(i) + " has a non-finite or out-of-range coordinate");
      double s = !cellData && !sv.empty() ? sv.at(i) : 0.0;
      if (!fitsFloat(s)) fail("point " + std::to_string(i) + " has a non-finite or out-of-range scalar");
      nodes[i] = {float(p[0]), float(p[1]), float(p[2]), float(s)};
    }
    if (order == NodeOrder::GlobalIds)
      for (size_t i = 0; i < np; ++i)
        if (part.globalNodeIds.index(i) < 0) fail("point " + std::to_string(i) + " has a negative or invalid global id");
    cells.reserve(nc);
    kept.reserve(nc);
    for (size_t c = 0; c < nc; ++c) {
      Slots cell{};
      const int64_t type = mixedIn ? part.cellTypes.index(c) : 10;
      if (type != 10 && !isNativeType(int(type)))
        fail("cell " + std::to_string(c) + " has type " + std::to_string(type) +
             ": expected 10 (tetrahedron), 11 (voxel), 12 (hexahedron), 13 (wedge) or 14 (pyramid)");
      cell.type = uint8_t(type);
      const int k = type == 10 ? 4 : 8;
      for (int j = 0; j < k; ++j) {
        int64_t v = conn.index(c, j);
        if (v < 0 || uint64_t(v) >= np)
          fail(std::string(type == 10 ? "tetrahedron " : "cell ") + std::to_string(c) + " uses point " +
               (v < 0 ? std::string("(invalid)") : std::to_string(v)) + ", outside [0, " + std::to_string(np) + ")");
        cell.v[j] = uint32_t(v);
      }
      if (cellData && !fitsFloat(sv.at(c))) fail("cell " + std::to_string(c) + " has a non-finite or out-of-range scalar");
      if (type == 10) {
        Cell tet{{cell.v[0], cell.v[1], cell.v[2], cell.v[3]}};
        switch (mesh::orient(nodes.data(), tet)) {
          case mesh::Orientation::ZeroVolume: ++out.report.zeroVolume; continue;
          case mesh::Orientation::Inverted: ++out.report.inverted; break;
          default: break;
        }
        for (int j = 0; j < 4; ++j) cell.v[j] = tet.v[j];
      } else {
        switch (mesh::orientNative(nodes.data(), int(type), cell.v)) {
          case mesh::Orientation::ZeroVolume: ++out.report.zeroVolume; continue;
          case mesh::Orientation::Inverted: ++out.report.inverted; break;
          case mesh::Orientation::SelfIntersecting: ++out.report.selfIntersecting; break;
          case mesh::Orientation::Positive: break;
        }
      }
      cells.push_back(cell);
      kept.push_back(uint32_t(c));
    }
  });
  // Every rank with cells must agree on what the scalars are and how nodes
  // are ordered; ranks without cells follow them.
  const bool has = nc > 0;
  double agree[4] = {has && cellData ? 1.0 : 0.0, has && !cellData ? 1.0 : 0.0, has ? double(int(order)) : -1.0,
                     has ? -double(int(order)) : -100.0};
  t.allreduceMax(agree);
  if (agree[0] > 0 && agree[1] > 0) throw InputError("ranks disagree: some give point scalars, others cell scalars");
  if (agree[2] >= 0 && agree[2] != -agree[3])
    throw InputError("ranks disagree on the node order (global ids on some ranks only?)");
  cellData = agree[0] > 0;
  if (agree[2] >= 0) order = NodeOrder(int(agree[2]));

  // Global cell ids: this rank's kept cells follow those of the ranks before it.
  std::vector<double> counts(size_t(P), 0.0);
  counts[size_t(me)] = double(cells.size());
  t.allreduceSum(counts);
  std::vector<uint64_t> firstOf(size_t(P) + 1, 0);
  for (int r = 0; r < P; ++r) firstOf[size_t(r) + 1] = firstOf[size_t(r)] + uint64_t(counts[size_t(r)]);
  const uint64_t first = firstOf[size_t(me)];

  // Destinations and per-destination records.
  ScalarRoute& route = out.route;
  route.sendPoints.assign(size_t(P), {});
  route.sendCells.assign(size_t(P), {});
  const bool roundRobin = distribution == Distribution::RoundRobin && P > 1;
  std::vector<std::vector<uint32_t>> cellsTo(static_cast<size_t>(P));
  for (size_t k = 0; k < cells.size(); ++k) cellsTo[roundRobin ? size_t((first + k) % uint64_t(P)) : size_t(me)].push_back(uint32_t(k));
  std::vector<std::vector<std::byte>> nodeOut(static_cast<size_t>(P)), cellOut(static_cast<size_t>(P));
  std::vector<uint32_t> slot(np, UINT32_MAX);
  for (int d = 0; d < P; ++d) {
    auto& list = cellsTo[size_t(d)];
    if (list.empty()) continue;
    auto& pts = route.sendPoints[size_t(d)];
    for (uint32_t k : list)
      for (int j = 0; j < (cells[k].type == 10 ? 4 : 8); ++j) {
        const uint32_t v = cells[k].v[j];
        if (slot[v] == UINT32_MAX) slot[v] = 0, pts.push_back(v);
      }
    std::sort(pts.begin(), pts.end());
    std::vector<NodeRecord> nr(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      const uint32_t p = pts[i];
      slot[p] = uint32_t(i);
      const uint64_t id = order == NodeOrder::GlobalIds ? uint64_t(part.globalNodeIds.index(p)) : uint64_t(p);
      nr[i] = {nodes[p].x, nodes[p].y, nodes[p].z, nodes[p].s, id};
    }
    std::vector<CellRecord> cr(list.size());
    auto& sc = route.sendCells[size_t(d)];
    sc.reserve(list.size());
    for (size_t i = 0; i < list.size(); ++i) {
      const uint32_t k = list[i];
      CellRecord& r = cr[i];
      r.type = cells[k].type;
      for (int j = 0; j < (r.type == 10 ? 4 : 8); ++j) r.v[j] = slot[cells[k].v[j]];
      r.s = cellData ? float(part.cellScalars.at(kept[k])) : 0.0f;
      sc.push_back(kept[k]);
    }
    for (uint32_t p : pts) slot[p] = UINT32_MAX;
    nodeOut[size_t(d)] = asBytes(nr);
    cellOut[size_t(d)] = asBytes(cr);
  }
  nodes = {};
  cells = {};
  route.moved = roundRobin;
  route.pointCount = np;
  route.cellCount = nc;
  std::vector<size_t> nodeSizes, cellSizes;
  auto nodesIn = fromBytes<NodeRecord>(exchange(nodeOut, route.moved, t, &nodeSizes));
  auto cellsIn = fromBytes<CellRecord>(exchange(cellOut, route.moved, t, &cellSizes));
  route.sources = 0;
  for (int s = 0; s < P; ++s) {
    route.sources += nodeSizes[size_t(s)] > 0;
    if (s != me) out.report.bytesReceived += nodeSizes[size_t(s)] + cellSizes[size_t(s)];
  }

  // Canonical order of the received nodes.
  const size_t n = nodesIn.size();
  struct Key {
    uint64_t hi;
    uint32_t lo;
    uint32_t index;
  };
  std::vector<Key> keys(n);
  for (size_t i = 0; i < n; ++i) {
    const NodeRecord& r = nodesIn[i];
    if (order == NodeOrder::Coordinates)
      keys[i] = {(uint64_t(orderedBits(r.x)) << 32) | orderedBits(r.y), orderedBits(r.z), uint32_t(i)};
    else
      keys[i] = {r.id, 0, uint32_t(i)};
  }
  auto less = [](const Key& a, const Key& b) {
    return a.hi != b.hi ? a.hi < b.hi : a.lo != b.lo ? a.lo < b.lo : a.index < b.index;
  };
  if (!std::is_sorted(keys.begin(), keys.end(), less)) std::sort(keys.begin(), keys.end(), less);
  TetMesh& m = out.mesh;
  m.field = part.field;
  m.nodes.resize(n);
  route.nodeFrom.resize(n);
  std::vector<uint32_t> newIndex(n);
  for (size_t i = 0; i < n; ++i) {
    const NodeRecord& r = nodesIn[keys[i].index];
    m.nodes[i] = {r.x, r.y, r.z, r.s};
    route.nodeFrom[i] = keys[i].index;
    newIndex[keys[i].index] = uint32_t(i);
  }
  nodesIn = {};
  keys = {};
  // Cells, with their indices into the concatenated node records.
  m.cells.resize(cellsIn.size());
  out.cellIds.resize(cellsIn.size());
  const bool anyNative = std::any_of(cellsIn.begin(), cellsIn.end(), [](const CellRecord& r) { return r.type != 10; });
  if (anyNative) m.cellTypes.resize(cellsIn.size()), m.cellTail.resize(cellsIn.size());
  if (cellData) m.cellScalars.resize(cellsIn.size());
  size_t c = 0, nodeBase = 0;
  for (int s = 0; s < P; ++s) {
    const size_t k = cellSizes[size_t(s)] / sizeof(CellRecord);
    // Source s's cell j has global id firstOf[s] + j; round robin sent this
    // rank those with id = me (mod P), in order.
    const uint64_t f0 = firstOf[size_t(s)];
    const uint64_t j0 = roundRobin ? (uint64_t(me) + uint64_t(P) - f0 % uint64_t(P)) % uint64_t(P) : 0;
    const uint64_t step = roundRobin ? uint64_t(P) : 1;
    for (size_t i = 0; i < k; ++i, ++c) {
      const CellRecord& r = cellsIn[c];
      for (int j = 0; j < 4; ++j) m.cells[c].v[j] = newIndex[nodeBase + r.v[j]];
      if (anyNative) {
        m.cellTypes[c] = uint8_t(r.type);
        if (r.type != 10)
          for (int j = 0; j < 4; ++j) m.cellTail[c].v[j] = newIndex[nodeBase + r.v[4 + j]];
      }
      out.cellIds[c] = f0 + j0 + i * step;
      if (cellData) m.cellScalars[c] = r.s;
    }
    nodeBase += nodeSizes[size_t(s)] / sizeof(NodeRecord);
  }
  globalScalarRange(m, t);
  return out;
}

void splitNativeCells(Assembled& a) {
  TetMesh& m = a.mesh;
  if (!m.mixed()) return;
  std::vector<Cell> cells;
  std::vector<uint64_t> ids;
  std::vector<float> values;
  std::vector<uint32_t>& parent = a.route.cellParent;
  cells.reserve(m.cells.size() * 2);
  // Ids keep the serial order: cell g's tetrahedra take 8 g + k (at most 6 per cell).
  for (size_t c = 0; c < m.cells.size(); ++c) {
    uint64_t k = 0;
    auto emit = [&](mesh::Tet4 t) {
      Cell cell{{t.v[0], t.v[1], t.v[2], t.v[3]}};
      if (mesh::orient(m.nodes.data(), cell) == mesh::Orientation::ZeroVolume) return;
      cells.push_back(cell);
      ids.push_back(a.cellIds.empty() ? 0 : a.cellIds[c] * 8 + k++);
      parent.push_back(uint32_t(c));
      if (!m.cellScalars.empty()) values.push_back(m.cellScalars[c]);
    };
    if (m.isTet(c)) {
      emit(mesh::Tet4{{m.cells[c].v[0], m.cells[c].v[1], m.cells[c].v[2], m.cells[c].v[3]}});
      continue;
    }
    uint32_t slot[8];
    m.cellNodes(c, slot);
    mesh::splitNative(slot, emit);
  }
  m.cells = std::move(cells);
  m.cellTypes = {};
  m.cellTail = {};
  if (!m.cellScalars.empty()) m.cellScalars = std::move(values);
  if (!a.cellIds.empty()) a.cellIds = std::move(ids);
}

void globalScalarRange(TetMesh& m, Transport& t) {
  double lo = 1e300, hi = -1e300;
  if (!m.cellScalars.empty()) {
    for (float s : m.cellScalars) lo = std::min(lo, double(s)), hi = std::max(hi, double(s));
  } else {
    for (size_t c = 0; c < m.cells.size(); ++c) {
      uint32_t v[8];
      const int k = m.cellNodes(c, v);
      for (int i = 0; i < k; ++i) lo = std::min(lo, double(m.nodes[v[i]].s)), hi = std::max(hi, double(m.nodes[v[i]].s));
    }
  }
  double r[2] = {lo, -hi};
  t.allreduceMin(r);
  m.scalarMin = r[0] < 1e300 ? r[0] : 0.0;
  m.scalarMax = r[0] < 1e300 ? -r[1] : 0.0;
}

void routeScalars(const ScalarRoute& route, const MeshPart& values, const std::vector<uint32_t>& cellOrder, TetMesh& mesh,
                  Transport& t) {
  const int P = t.size(), me = t.rank();
  bool cellData = !values.cellScalars.empty();
  const ArrayView& sv = cellData ? values.cellScalars : values.pointScalars;
  const std::string who = !values.source.empty() ? values.source : P > 1 ? "rank " + std::to_string(me) : "mesh";
  const bool has = !sv.empty();
  double agree[2] = {has && cellData ? 1.0 : 0.0, has && !cellData ? 1.0 : 0.0};
  t.allreduceMax(agree);
  if (agree[0] > 0 && agree[1] > 0) throw InputError("ranks disagree: some give point scalars, others cell scalars");
  cellData = agree[0] > 0;
  std::vector<std::vector<std::byte>> out(static_cast<size_t>(P));
  allOrFail(t, [&] {
    if (sv.components != 1 && !sv.empty()) throw InputError(who + ": scalars need 1 component");
    const size_t want = cellData ? route.cellCount : route.pointCount;
    if (sv.count != want && (has || want > 0))
      throw InputError(who + ": " + std::to_string(sv.count) + " new " + (cellData ? "cell" : "point") +
                       " values for " + std::to_string(want) + (cellData ? " cells" : " points"));
    for (int d = 0; d < P; ++d) {
      const auto& list = cellData ? route.sendCells[size_t(d)] : route.sendPoints[size_t(d)];
      std::vector<float> v(list.size());
      for (size_t i = 0; i < list.size(); ++i) {
        if (list[i] >= sv.count)
          throw InputError(who + ": " + std::to_string(sv.count) + " scalars, but the mesh has more " +
                           (cellData ? "cells" : "points"));
        const double x = sv.at(list[i]);
        if (!fitsFloat(x))
          throw InputError(who + ": " + (cellData ? "cell " : "point ") + std::to_string(list[i]) +
                           " has a non-finite or out-of-range scalar");
        v[i] = float(x);
      }
      out[size_t(d)] = asBytes(v);
    }
  });
  auto in = fromBytes<float>(exchange(out, route.moved, t, nullptr));
  if (cellData) {
    mesh.cellScalars.resize(mesh.cells.size());
    for (size_t c = 0; c < mesh.cells.size(); ++c) {
      const uint32_t a = cellOrder.empty() ? uint32_t(c) : cellOrder[c];  // the assembled cell
      mesh.cellScalars[c] = in[route.cellParent.empty() ? a : route.cellParent[a]];
    }
  } else {
    mesh.cellScalars.clear();
    for (size_t i = 0; i < mesh.nodes.size(); ++i) mesh.nodes[i].s = in[route.nodeFrom[i]];
  }
  mesh.field = values.field;
  globalScalarRange(mesh, t);
}

}  // namespace tetvr::partition
