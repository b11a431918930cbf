#include "partition/decomposition.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <numeric>
#include <atomic>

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

Assembled assemble(const MeshPart& part, Distribution distribution, Transport& t, const SetupThreads& th,
                   TetMesh* owner) {
  const int P = t.size(), me = t.rank();
  const std::string who = !part.source.empty() ? part.source : P > 1 ? "rank " + std::to_string(me) : "mesh";
  NodeOrder order = part.order == NodeOrder::Auto
                        ? (part.globalNodeIds.empty() ? NodeOrder::Coordinates : NodeOrder::GlobalIds)
                        : part.order;
  const bool mixedIn = !part.cells.empty() || !part.cellTypes.empty();
  const ArrayView& conn = mixedIn ? part.cells : part.tets;
  const size_t np = part.points.count, nc = conn.count;
  bool cellData = !part.cellScalars.empty();
  const bool roundRobin = distribution == Distribution::RoundRobin && P > 1;
  constexpr size_t kGrain = size_t(1) << 15;
  constexpr uint32_t kDropped = UINT32_MAX;  // (a kept cell's indices are below 2^32 - 16)
  Assembled out;
  // The owner's arrays are taken as they are: a tetrahedral mesh viewed
  // whole (viewAsPart) whose cells stay on this rank.
  const bool take =
      owner && !roundRobin && !mixedIn && !owner->mixed() && nc > 0 && owner->cells.size() == nc &&
      owner->nodes.size() == np && part.tets.data == owner->cells.data() && part.tets.type == ScalarType::UInt32 &&
      part.tets.tupleStride() == ptrdiff_t(sizeof(Cell)) && part.points.data == &owner->nodes[0].x &&
      part.points.type == ScalarType::Float32 && part.points.tupleStride() == ptrdiff_t(sizeof(Node)) &&
      (cellData ? part.cellScalars.data == owner->cellScalars.data() && part.cellScalars.type == ScalarType::Float32 &&
                      part.cellScalars.count == owner->cellScalars.size() && part.cellScalars.tupleStride() == 4
                : part.pointScalars.empty() ||
                      (part.pointScalars.data == &owner->nodes[0].s && part.pointScalars.type == ScalarType::Float32 &&
                       part.pointScalars.tupleStride() == ptrdiff_t(sizeof(Node))));
  out.report.tookOwner = take;
  std::vector<Node> nodes;
  std::vector<Cell> cv;          // the kept cells (a native cell's first four slots)
  std::vector<uint8_t> types;    // mixed input: each kept cell's type
  std::vector<CellTail> tails;   // mixed input: a native cell's last four slots (zero for a tetrahedron)
  std::vector<float> values;     // cell data
  std::vector<uint32_t> kept;    // the part's index of each kept cell (empty: every cell kept)
  double clock = t.wtime();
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
    th.stage("checking the points");
    const bool pointValues = !cellData && !sv.empty();
    if (take) nodes = std::move(owner->nodes);
    else nodes.resize(np);
    {
      FirstFailure ff(SetupThreads::chunkCount(np, kGrain));
      th.forChunks(np, kGrain, [&](size_t k, size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) {
          const double p[3] = {take ? double(nodes[i].x) : part.points.at(i, 0),
                               take ? double(nodes[i].y) : part.points.at(i, 1),
                               take ? double(nodes[i].z) : part.points.at(i, 2)};
          for (double c : p)
            if (!fitsFloat(c)) {
              ff.byChunk[k] = "point " + std::to_string(i) + " has a non-finite or out-of-range coordinate";
              return;
            }
          const double s = !pointValues ? 0.0 : take ? double(nodes[i].s) : sv.at(i);
          if (!fitsFloat(s)) {
            ff.byChunk[k] = "point " + std::to_string(i) + " has a non-finite or out-of-range scalar";
            return;
          }
          nodes[i] = {float(p[0]), float(p[1]), float(p[2]), float(s)};
        }
      });
      if (const std::string* m = ff.first()) fail(*m);
    }
    if (order == NodeOrder::GlobalIds) {
      FirstFailure ff(SetupThreads::chunkCount(np, kGrain));
      th.forChunks(np, kGrain, [&](size_t k, size_t b, size_t e) {
        for (size_t i = b; i < e; ++i)
          if (part.globalNodeIds.index(i) < 0) {
            ff.byChunk[k] = "point " + std::to_string(i) + " has a negative or invalid global id";
            return;
          }
      });
      if (const std::string* m = ff.first()) fail(*m);
    }
    th.stage("checking and orienting the cells");
    if (take) cv = std::move(owner->cells);
    else cv.resize(nc);
    if (mixedIn) types.resize(nc), tails.resize(nc);
    if (cellData) {
      if (take) values = std::move(owner->cellScalars);
      else values.resize(nc);
    }
    const size_t chunks = SetupThreads::chunkCount(nc, kGrain);
    std::vector<AssembleReport> counts(chunks);
    FirstFailure ff(chunks);
    th.forChunks(nc, kGrain, [&](size_t k, size_t b, size_t e) {
      AssembleReport& n = counts[k];
      for (size_t c = b; c < e; ++c) {
        uint32_t v[8] = {};
        const int64_t type = mixedIn ? part.cellTypes.index(c) : 10;
        if (type != 10 && !isNativeType(int(type))) {
          ff.byChunk[k] = "cell " + std::to_string(c) + " has type " + std::to_string(type) +
                          ": expected 10 (tetrahedron), 11 (voxel), 12 (hexahedron), 13 (wedge) or 14 (pyramid)";
          return;
        }
        const int slots = type == 10 ? 4 : 8;
        for (int j = 0; j < slots; ++j) {
          const int64_t x = take ? int64_t(cv[c].v[j]) : conn.index(c, j);
          if (x < 0 || uint64_t(x) >= np) {
            ff.byChunk[k] = std::string(type == 10 ? "tetrahedron " : "cell ") + std::to_string(c) + " uses point " +
                            (x < 0 ? std::string("(invalid)") : std::to_string(x)) + ", outside [0, " +
                            std::to_string(np) + ")";
            return;
          }
          v[j] = uint32_t(x);
        }
        if (cellData) {
          const double s = take ? double(values[c]) : sv.at(c);
          if (!fitsFloat(s)) {
            ff.byChunk[k] = "cell " + std::to_string(c) + " has a non-finite or out-of-range scalar";
            return;
          }
          values[c] = float(s);
        }
        mesh::Orientation o;
        if (type == 10) {
          Cell tet{{v[0], v[1], v[2], v[3]}};
          o = mesh::orient(nodes.data(), tet);
          for (int j = 0; j < 4; ++j) v[j] = tet.v[j];
        } else {
          o = mesh::orientNative(nodes.data(), int(type), v);
        }
        switch (o) {
          case mesh::Orientation::ZeroVolume: ++n.zeroVolume; cv[c].v[0] = kDropped; continue;
          case mesh::Orientation::Inverted: ++n.inverted; break;
          case mesh::Orientation::SelfIntersecting: ++n.selfIntersecting; break;
          case mesh::Orientation::Positive: break;
        }
        for (int j = 0; j < 4; ++j) cv[c].v[j] = v[j];
        if (mixedIn) {
          types[c] = uint8_t(type);
          for (int j = 0; j < 4; ++j) tails[c].v[j] = v[4 + j];
        }
      }
    });
    if (const std::string* m = ff.first()) fail(*m);
    for (const AssembleReport& n : counts) {
      out.report.zeroVolume += n.zeroVolume;
      out.report.inverted += n.inverted;
      out.report.selfIntersecting += n.selfIntersecting;
    }
    if (out.report.zeroVolume) {  // keep the others, in order
      kept.reserve(nc - out.report.zeroVolume);
      size_t w = 0;
      for (size_t c = 0; c < nc; ++c) {
        if (cv[c].v[0] == kDropped) continue;
        kept.push_back(uint32_t(c));
        cv[w] = cv[c];
        if (mixedIn) types[w] = types[c], tails[w] = tails[c];
        if (cellData) values[w] = values[c];
        ++w;
      }
      cv.resize(w);
      if (mixedIn) types.resize(w), tails.resize(w);
      if (cellData) values.resize(w);
    }
  });
  if (owner) *owner = TetMesh{};  // read: the caller's copy goes now, not after the set-up
  out.report.checkSeconds = t.wtime() - clock;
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
  std::vector<double> rankCells(size_t(P), 0.0);
  rankCells[size_t(me)] = double(cv.size());
  t.allreduceSum(rankCells);
  uint64_t first = 0;
  for (int r = 0; r < me; ++r) first += uint64_t(rankCells[size_t(r)]);
  const size_t nk = cv.size();
  const bool anyNative = std::any_of(types.begin(), types.end(), [](uint8_t y) { return y != 10; });
  auto partCell = [&](size_t k) { return kept.empty() ? uint32_t(k) : kept[k]; };
  auto idOf = [&](uint32_t p) {
    return order == NodeOrder::GlobalIds ? uint64_t(part.globalNodeIds.index(p)) : uint64_t(p);
  };

  ScalarRoute& route = out.route;
  route.sendPoints.assign(size_t(P), {});
  route.sendCells.assign(size_t(P), {});
  route.moved = roundRobin;
  route.pointCount = np;
  route.cellCount = nc;
  TetMesh& m = out.mesh;
  m.field = part.field;
  struct Key {
    uint64_t hi;
    uint32_t lo;
    uint32_t index;
  };
  auto less = [](const Key& a, const Key& b) {
    return a.hi != b.hi ? a.hi < b.hi : a.lo != b.lo ? a.lo < b.lo : a.index < b.index;
  };
  auto keyOf = [&](float x, float y, float z, uint64_t id, uint32_t i) {
    return order == NodeOrder::Coordinates ? Key{(uint64_t(orderedBits(x)) << 32) | orderedBits(y), orderedBits(z), i}
                                           : Key{id, 0, i};
  };
  // Canonical order of n nodes: keyAt(i) is node i's key; put(j, i) makes
  // node i the j-th. Returns the keys' sort, done on the threads.
  auto canonical = [&](size_t n, auto keyAt) {
    std::vector<Key> keys(n);
    th.forChunks(n, kGrain, [&](size_t, size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) keys[i] = keyAt(i);
    });
    if (!std::is_sorted(keys.begin(), keys.end(), less)) th.sort(keys, less);
    return keys;
  };

  if (!roundRobin) {
    // The cells stay: orient, order and renumber them in place.
    clock = t.wtime();
    th.stage("ordering the nodes");
    out.idFirst = first, out.idStep = 1;
    route.allCells = out.report.zeroVolume == 0;
    route.sendCells[size_t(me)] = std::move(kept);
    std::vector<uint8_t> used(np, 0);
    th.forChunks(nk, kGrain, [&](size_t, size_t b, size_t e) {
      for (size_t c = b; c < e; ++c) {
        for (uint32_t v : cv[c].v) std::atomic_ref<uint8_t>(used[v]).store(1, std::memory_order_relaxed);
        if (anyNative && types[c] != 10)
          for (uint32_t v : tails[c].v) std::atomic_ref<uint8_t>(used[v]).store(1, std::memory_order_relaxed);
      }
    });
    auto& pts = route.sendPoints[size_t(me)];  // the points used, in increasing index
    pts.reserve(size_t(std::count(used.begin(), used.end(), uint8_t(1))));
    for (size_t i = 0; i < np; ++i)
      if (used[i]) pts.push_back(uint32_t(i));
    used = {};
    route.sources = pts.empty() ? 0 : 1;
    const size_t n = pts.size();
    std::vector<Key> keys = canonical(n, [&](size_t i) {
      const Node& a = nodes[pts[i]];
      return keyOf(a.x, a.y, a.z, idOf(pts[i]), uint32_t(i));
    });
    m.nodes.resize(n);
    route.nodeFrom.resize(n);
    std::vector<uint32_t> newIndex(np);
    th.forChunks(n, kGrain, [&](size_t, size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) {
        const uint32_t j = keys[i].index;
        m.nodes[i] = nodes[pts[j]];
        route.nodeFrom[i] = j;
        newIndex[pts[j]] = uint32_t(i);
      }
    });
    nodes = {};
    keys = {};
    th.forChunks(nk, kGrain, [&](size_t, size_t b, size_t e) {
      for (size_t c = b; c < e; ++c) {
        for (uint32_t& v : cv[c].v) v = newIndex[v];
        if (anyNative && types[c] != 10)
          for (uint32_t& v : tails[c].v) v = newIndex[v];
      }
    });
    m.cells = std::move(cv);
    if (anyNative) m.cellTypes = std::move(types), m.cellTail = std::move(tails);
    if (cellData) m.cellScalars = std::move(values);
    out.report.orderSeconds = t.wtime() - clock;
  } else {
    // Round robin: global cell g goes to rank g mod P as node and cell
    // records (written straight into the byte buffers that travel).
    clock = t.wtime();
    th.stage("dealing the cells");
    out.idFirst = uint64_t(me), out.idStep = uint64_t(P);
    std::vector<std::vector<std::byte>> nodeOut(static_cast<size_t>(P)), cellOut(static_cast<size_t>(P));
    std::vector<uint32_t> slot(np, UINT32_MAX);
    auto slotsOf = [&](size_t k, uint32_t v[8]) {
      for (int j = 0; j < 4; ++j) v[j] = cv[k].v[j];
      if (anyNative && types[k] != 10)
        for (int j = 0; j < 4; ++j) v[4 + j] = tails[k].v[j];
      return anyNative && types[k] != 10 ? 8 : 4;
    };
    for (int d = 0; d < P; ++d) {
      // This rank's kept cells k with (first + k) mod P = d.
      const size_t k0 = size_t((uint64_t(d) + uint64_t(P) - first % uint64_t(P)) % uint64_t(P));
      if (k0 >= nk) continue;
      const size_t count = (nk - k0 + size_t(P) - 1) / size_t(P);
      auto& pts = route.sendPoints[size_t(d)];
      for (size_t k = k0; k < nk; k += size_t(P)) {
        uint32_t v[8];
        const int q = slotsOf(k, v);
        for (int j = 0; j < q; ++j)
          if (slot[v[j]] == UINT32_MAX) slot[v[j]] = 0, pts.push_back(v[j]);
      }
      std::sort(pts.begin(), pts.end());
      nodeOut[size_t(d)].resize(pts.size() * sizeof(NodeRecord));
      for (size_t i = 0; i < pts.size(); ++i) {
        const uint32_t p = pts[i];
        slot[p] = uint32_t(i);
        const NodeRecord r{nodes[p].x, nodes[p].y, nodes[p].z, nodes[p].s, idOf(p)};
        std::memcpy(nodeOut[size_t(d)].data() + i * sizeof r, &r, sizeof r);
      }
      cellOut[size_t(d)].resize(count * sizeof(CellRecord));
      auto& sc = route.sendCells[size_t(d)];
      sc.reserve(count);
      size_t i = 0;
      for (size_t k = k0; k < nk; k += size_t(P), ++i) {
        CellRecord r{};
        uint32_t v[8];
        const int q = slotsOf(k, v);
        r.type = mixedIn ? types[k] : 10;
        for (int j = 0; j < q; ++j) r.v[j] = slot[v[j]];
        r.s = cellData ? values[k] : 0.0f;
        std::memcpy(cellOut[size_t(d)].data() + i * sizeof r, &r, sizeof r);
        sc.push_back(partCell(k));
      }
      for (uint32_t p : pts) slot[p] = UINT32_MAX;
    }
    nodes = {}, cv = {}, types = {}, tails = {}, values = {}, kept = {}, slot = {};
    std::vector<size_t> nodeSizes, cellSizes;
    const std::vector<std::byte> nodesIn = exchange(nodeOut, true, t, &nodeSizes);
    const std::vector<std::byte> cellsIn = exchange(cellOut, true, t, &cellSizes);
    route.sources = 0;
    for (int s = 0; s < P; ++s) {
      route.sources += nodeSizes[size_t(s)] > 0;
      if (s != me) out.report.bytesReceived += nodeSizes[size_t(s)] + cellSizes[size_t(s)];
    }
    out.report.exchangeSeconds = t.wtime() - clock;
    clock = t.wtime();
    th.stage("ordering the nodes");
    auto nodeAt = [&](size_t i) {
      NodeRecord r;
      std::memcpy(&r, nodesIn.data() + i * sizeof r, sizeof r);
      return r;
    };
    const size_t n = nodesIn.size() / sizeof(NodeRecord);
    std::vector<Key> keys = canonical(n, [&](size_t i) {
      const NodeRecord r = nodeAt(i);
      return keyOf(r.x, r.y, r.z, r.id, uint32_t(i));
    });
    m.nodes.resize(n);
    route.nodeFrom.resize(n);
    std::vector<uint32_t> newIndex(n);
    th.forChunks(n, kGrain, [&](size_t, size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) {
        const NodeRecord r = nodeAt(keys[i].index);
        m.nodes[i] = {r.x, r.y, r.z, r.s};
        route.nodeFrom[i] = keys[i].index;
        newIndex[keys[i].index] = uint32_t(i);
      }
    });
    keys = {};
    // Cells, with their indices into the concatenated node records.
    const size_t cells = cellsIn.size() / sizeof(CellRecord);
    auto cellAt = [&](size_t c) {
      CellRecord r;
      std::memcpy(&r, cellsIn.data() + c * sizeof r, sizeof r);
      return r;
    };
    bool native = false;
    for (size_t c = 0; c < cells && !native; ++c) native = cellAt(c).type != 10;
    m.cells.resize(cells);
    if (native) m.cellTypes.resize(cells), m.cellTail.resize(cells);
    if (cellData) m.cellScalars.resize(cells);
    std::vector<size_t> baseOf(size_t(P) + 1, 0), cellBase(size_t(P) + 1, 0);
    for (int s = 0; s < P; ++s) {
      baseOf[size_t(s) + 1] = baseOf[size_t(s)] + nodeSizes[size_t(s)] / sizeof(NodeRecord);
      cellBase[size_t(s) + 1] = cellBase[size_t(s)] + cellSizes[size_t(s)] / sizeof(CellRecord);
    }
    th.forChunks(cells, kGrain, [&](size_t, size_t b, size_t e) {
      int s = int(std::upper_bound(cellBase.begin(), cellBase.end(), b) - cellBase.begin()) - 1;
      for (size_t c = b; c < e; ++c) {
        while (c >= cellBase[size_t(s) + 1]) ++s;
        const size_t nodeBase = baseOf[size_t(s)];
        const CellRecord r = cellAt(c);
        for (int j = 0; j < 4; ++j) m.cells[c].v[j] = newIndex[nodeBase + r.v[j]];
        if (native) {
          m.cellTypes[c] = uint8_t(r.type);
          if (r.type != 10)
            for (int j = 0; j < 4; ++j) m.cellTail[c].v[j] = newIndex[nodeBase + r.v[4 + j]];
        }
        if (cellData) m.cellScalars[c] = r.s;
      }
    });
    out.report.orderSeconds = t.wtime() - clock;
  }
  globalScalarRange(m, t, th);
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
      ids.push_back((a.cellIds.empty() ? a.idFirst + c * a.idStep : a.cellIds[c]) * 8 + k++);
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
  a.cellIds = std::move(ids);
}

void globalScalarRange(TetMesh& m, Transport& t, const SetupThreads& th) {
  // Per chunk, then over the chunks: a min and a max are the same in any order.
  const bool cells = !m.cellScalars.empty();
  const size_t n = m.cells.size(), grain = size_t(1) << 16;
  std::vector<double> lo(SetupThreads::chunkCount(n, grain), 1e300), hi(lo.size(), -1e300);
  th.forChunks(n, grain, [&](size_t k, size_t b, size_t e) {
    double l = 1e300, h = -1e300;
    for (size_t c = b; c < e; ++c) {
      if (cells) {
        l = std::min(l, double(m.cellScalars[c])), h = std::max(h, double(m.cellScalars[c]));
        continue;
      }
      uint32_t v[8];
      const int q = m.cellNodes(c, v);
      for (int i = 0; i < q; ++i) l = std::min(l, double(m.nodes[v[i]].s)), h = std::max(h, double(m.nodes[v[i]].s));
    }
    lo[k] = l, hi[k] = h;
  });
  double r[2] = {1e300, 1e300};
  for (size_t k = 0; k < lo.size(); ++k) r[0] = std::min(r[0], lo[k]), r[1] = std::min(r[1], -hi[k]);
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
      const bool every = cellData && route.allCells && d == me;  // (every cell, in order: list left empty)
      const size_t count = every ? route.cellCount : list.size();
      std::vector<float> v(count);
      for (size_t i = 0; i < count; ++i) {
        const size_t at = every ? i : list[i];
        if (at >= sv.count)
          throw InputError(who + ": " + std::to_string(sv.count) + " scalars, but the mesh has more " +
                           (cellData ? "cells" : "points"));
        const double x = sv.at(at);
        if (!fitsFloat(x))
          throw InputError(who + ": " + (cellData ? "cell " : "point ") + std::to_string(at) +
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
