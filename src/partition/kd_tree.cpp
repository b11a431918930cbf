#include "partition/kd_tree.hpp"

#include <algorithm>
#include <cfloat>
#include <cstring>
#include <functional>
#include <type_traits>
#include <utility>

namespace tetvr::partition {
namespace {
// The bounds of nodes, in the nodes' own (finite, checked) floats: plain
// comparisons the compiler keeps in registers, where Bounds::extend calls
// fmin and fmax on doubles for each node. The same extremes either way.
struct FloatBox {
  float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
  bool any = false;
  void add(const Node& n) {
    const float p[3] = {n.x, n.y, n.z};
    for (int a = 0; a < 3; ++a) lo[a] = p[a] < lo[a] ? p[a] : lo[a], hi[a] = p[a] > hi[a] ? p[a] : hi[a];
    any = true;
  }
  Bounds bounds() const {
    Bounds b;
    if (any) b.lo = Vec3(lo[0], lo[1], lo[2]), b.hi = Vec3(hi[0], hi[1], hi[2]);
    return b;
  }
};
}  // namespace

KdTree buildKdTree(TetMesh& mesh, int nregions, Transport& comm, CellIdRule ids, const SetupThreads& th) {
  if (nregions < 1) throw InputError("regions must be at least 1");
  const size_t n = mesh.cells.size();
  constexpr size_t kGrain = size_t(1) << 15;
  const size_t chunks = SetupThreads::chunkCount(n, kGrain);
  th.stage("building the k-d tree");
  // A cell's centroid: the mean of its node slots (a tetrahedron's four).
  std::vector<float> centroid(n * 3);
  std::vector<Bounds> chunkBounds(chunks);  // the root box: the global bounds of all nodes used
  th.forChunks(n, kGrain, [&](size_t k, size_t b, size_t e) {
    FloatBox box;
    for (size_t c = b; c < e; ++c) {
      uint32_t v[8];
      const int q = mesh.cellNodes(c, v);
      for (int a = 0; a < 3; ++a) {
        double s = 0;
        for (int i = 0; i < q; ++i) s += (&mesh.nodes[v[i]].x)[a];
        centroid[3 * c + size_t(a)] = float(s / q);
      }
      for (int i = 0; i < q; ++i) box.add(mesh.nodes[v[i]]);
    }
    chunkBounds[k] = box.bounds();
  });
  Bounds local;
  for (const Bounds& b : chunkBounds)
    if (!b.empty()) local.extend(b);
  double lo[3] = {local.lo.x, local.lo.y, local.lo.z}, hi[3] = {local.hi.x, local.hi.y, local.hi.z};
  comm.allreduceMin(lo);
  comm.allreduceMax(hi);

  KdTree tree;
  std::vector<std::vector<uint32_t>> members(1);
  members[0].resize(n);
  th.forChunks(n, kGrain, [&](size_t, size_t b, size_t e) {
    for (size_t c = b; c < e; ++c) members[0][c] = uint32_t(c);
  });
  tree.regions.push_back({});
  tree.regions[0].box.lo = Vec3(lo[0], lo[1], lo[2]);
  tree.regions[0].box.hi = Vec3(hi[0], hi[1], hi[2]);
  double total = double(n);
  comm.allreduceSum({&total, 1});
  tree.regions[0].globalCells = total;
  tree.nodes.push_back({});
  tree.nodes[0].region = 0;
  std::vector<int> leafNode{0};
  std::vector<char> splittable{1};
  std::vector<int> fails{0};

  while (int(tree.regions.size()) < nregions) {
    // The host chooses the region with the most cells overall.
    double pick = -1;
    if (comm.rank() == 0) {
      double best = 1;  // a region needs at least 2 cells to split
      for (size_t r = 0; r < tree.regions.size(); ++r)
        if (splittable[r] && tree.regions[r].globalCells > best) {
          best = tree.regions[r].globalCells;
          pick = double(r);
        }
    }
    comm.broadcast({&pick, 1}, 0);
    if (pick < 0) break;
    const int r = int(pick);
    KdRegion& reg = tree.regions[size_t(r)];
    const int axis = reg.level % 3;
    // Local median proposal along the axis.
    auto& mem = members[size_t(r)];
    const SetupThreads& split = th;
    double proposal[2] = {0, 0};
    if (!mem.empty()) {
      std::vector<float> vals(mem.size());
      split.forChunks(mem.size(), kGrain, [&](size_t, size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) vals[i] = centroid[3 * mem[i] + size_t(axis)];
      });
      auto mid = vals.begin() + long(vals.size() / 2);
      std::nth_element(vals.begin(), mid, vals.end());
      proposal[0] = *mid;
      proposal[1] = 1;
    }
    auto all = comm.gather(proposal, 0);
    double cut = 0;
    if (comm.rank() == 0) {
      double s = 0, k = 0;
      for (size_t i = 0; i + 1 < all.size(); i += 2)
        if (all[i + 1] > 0) {
          s += all[i];
          k += 1;
        }
      cut = s / k;
    }
    comm.broadcast({&cut, 1}, 0);
    // Each side keeps the members' order: chunk by chunk, then joined in chunk order.
    std::vector<uint32_t> left, right;
    {
      const size_t k = SetupThreads::chunkCount(mem.size(), kGrain);
      std::vector<size_t> leftOf(k + 1, 0);
      split.forChunks(mem.size(), kGrain, [&](size_t q, size_t b, size_t e) {
        size_t l = 0;
        for (size_t i = b; i < e; ++i) l += centroid[3 * mem[i] + size_t(axis)] < cut;
        leftOf[q + 1] = l;
      });
      for (size_t q = 0; q < k; ++q) leftOf[q + 1] += leftOf[q];
      left.resize(leftOf[k]);
      right.resize(mem.size() - leftOf[k]);
      split.forChunks(mem.size(), kGrain, [&](size_t q, size_t b, size_t e) {
        size_t l = leftOf[q], rr = b - leftOf[q];
        for (size_t i = b; i < e; ++i) {
          const uint32_t c = mem[i];
          if (centroid[3 * c + size_t(axis)] < cut) left[l++] = c;
          else right[rr++] = c;
        }
      });
    }
    double counts[2] = {double(left.size()), double(right.size())};
    comm.allreduceSum(counts);
    if (counts[0] == 0 || counts[1] == 0) {
      // All centroids on one side along this axis: try the next axis; after
      // three failed axes the region cannot be split.
      reg.level += 1;
      if (++fails[size_t(r)] >= 3) splittable[size_t(r)] = 0;
      continue;
    }
    // Split: the left child keeps index r, the right child is appended.
    KdRegion child = reg;
    Bounds lbox = reg.box, rbox = reg.box;
    lbox.hi[axis] = cut;
    rbox.lo[axis] = cut;
    int level = reg.level + 1;
    reg.box = lbox;
    reg.level = level;
    reg.globalCells = counts[0];
    child.box = rbox;
    child.level = level;
    child.globalCells = counts[1];
    int parent = leafNode[size_t(r)];
    tree.nodes[size_t(parent)].axis = axis;
    tree.nodes[size_t(parent)].cut = cut;
    tree.nodes[size_t(parent)].region = -1;
    int ln = int(tree.nodes.size()), rn = ln + 1;
    tree.nodes[size_t(parent)].child[0] = ln;
    tree.nodes[size_t(parent)].child[1] = rn;
    tree.nodes.push_back({});
    tree.nodes.push_back({});
    tree.nodes[size_t(ln)].region = r;
    tree.nodes[size_t(rn)].region = int(tree.regions.size());
    leafNode[size_t(r)] = ln;
    leafNode.push_back(rn);
    tree.regions.push_back(child);
    splittable.push_back(1);
    fails[size_t(r)] = 0;
    fails.push_back(0);
    members[size_t(r)] = std::move(left);
    members.push_back(std::move(right));
  }

  centroid = {};
  // Reorder this rank's cells region by region; agree on the true bounds and
  // on the range of global cell ids.
  const size_t R = tree.regions.size();
  const uint64_t P = uint64_t(comm.size()), me = uint64_t(comm.rank());
  auto globalId = [&](uint32_t c) {
    return ids.list && !ids.list->empty() ? (*ids.list)[c]
           : ids.step ? ids.first + uint64_t(c) * ids.step
                      : uint64_t(c) * P + me;
  };
  // A region's cells in global id order: the serial visiting order, which
  // the ordered merge relies on (each rank's segments come in that order).
  // (Ids increase with the local index, and a split keeps the members'
  // order: this is a check, not a sort, unless a caller's ids say otherwise.)
  th.forChunks(R, 1, [&](size_t r, size_t, size_t) {
    auto& mem = members[r];
    auto byId = [&](uint32_t a, uint32_t b) { return globalId(a) < globalId(b); };
    if (!std::is_sorted(mem.begin(), mem.end(), byId)) std::sort(mem.begin(), mem.end(), byId);
  });
  tree.cellOrder.resize(n);
  {
    uint32_t at = 0;
    for (size_t r = 0; r < R; ++r) {
      tree.regions[r].begin = at;
      std::copy(members[r].begin(), members[r].end(), tree.cellOrder.begin() + at);
      at += uint32_t(members[r].size());
      tree.regions[r].end = at;
      members[r] = {};
    }
  }
  members = {};
  const std::vector<uint32_t>& order = tree.cellOrder;
  // The true bounds of each region's cells: per chunk of the new order, then
  // joined (a min and a max: the same in any order).
  std::vector<std::vector<std::pair<size_t, Bounds>>> partial(chunks);
  th.forChunks(n, kGrain, [&](size_t k, size_t b, size_t e) {
    size_t r = 0;
    while (tree.regions[r].end <= b) ++r;
    FloatBox box;
    for (size_t i = b; i < e; ++i) {
      while (i >= tree.regions[r].end) {
        partial[k].push_back({r, box.bounds()});
        box = FloatBox{};
        ++r;
      }
      uint32_t v[8];
      const int q = mesh.cellNodes(order[i], v);
      for (int j = 0; j < q; ++j) box.add(mesh.nodes[v[j]]);
    }
    partial[k].push_back({r, box.bounds()});
  });
  std::vector<double> bnd(8 * R);
  {
    std::vector<Bounds> boxes(R);
    for (auto& list : partial)
      for (auto& [r, box] : list)
        if (!box.empty()) boxes[r].extend(box);
    for (size_t r = 0; r < R; ++r) {
      const KdRegion& reg = tree.regions[r];
      for (int a = 0; a < 3; ++a) {
        bnd[8 * r + size_t(a)] = boxes[r].lo[a];
        bnd[8 * r + 3 + size_t(a)] = -boxes[r].hi[a];
      }
      const bool any = reg.end > reg.begin;
      bnd[8 * r + 6] = any ? double(globalId(order[reg.begin])) : 1e300;
      bnd[8 * r + 7] = any ? -double(globalId(order[reg.end - 1])) : 1e300;
    }
  }
  // The cells (and their types, tails and values) in the new order.
  auto permute = [&](auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    std::vector<T> w(v.size());
    th.forChunks(n, kGrain, [&](size_t, size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) w[i] = v[order[i]];
    });
    v = std::move(w);
  };
  th.stage("ordering the cells");
  permute(mesh.cells);
  if (mesh.mixed()) permute(mesh.cellTypes), permute(mesh.cellTail);
  if (!mesh.cellScalars.empty()) permute(mesh.cellScalars);
  comm.allreduceMin(bnd);
  for (size_t r = 0; r < R; ++r)
    for (int a = 0; a < 3; ++a) {
      tree.regions[r].cellBounds.lo[a] = bnd[8 * r + size_t(a)];
      tree.regions[r].cellBounds.hi[a] = -bnd[8 * r + 3 + size_t(a)];
    }
  if (P > 1) {
    double spans = 0;
    for (size_t r = 0; r < R; ++r)
      if (bnd[8 * r + 6] < 1e300) spans += -bnd[8 * r + 7] - bnd[8 * r + 6] + 1;
    const double scale = std::min(1.0, 2147483648.0 / std::max(1.0, spans));
    tree.cellPlace.resize(n);
    for (size_t r = 0; r < R; ++r) {
      KdRegion& reg = tree.regions[r];
      if (bnd[8 * r + 6] >= 1e300) continue;  // no cells on any rank
      const double g0 = bnd[8 * r + 6];
      reg.placeWidth = uint32_t((-bnd[8 * r + 7] - g0 + 1) * scale) + 1;
      for (size_t i = reg.begin; i < reg.end; ++i) tree.cellPlace[i] = uint32_t((double(globalId(order[i])) - g0) * scale);
    }
  }
  return tree;
}

std::vector<int> KdTree::viewOrder(const Vec3& eye, const Vec3& dir, bool parallel) const {
  std::vector<int> order;
  order.reserve(regions.size());
  std::function<void(int)> visit = [&](int ni) {
    const KdNode& nd = nodes[size_t(ni)];
    if (nd.axis < 0) {
      order.push_back(nd.region);
      return;
    }
    // The child on the viewer's side of the cut comes first.
    bool leftFirst = parallel ? dir[nd.axis] > 0 : eye[nd.axis] < nd.cut;
    visit(nd.child[leftFirst ? 0 : 1]);
    visit(nd.child[leftFirst ? 1 : 0]);
  };
  visit(0);
  return order;
}

uint64_t KdTree::hash() const {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* p, size_t n) {
    const unsigned char* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  for (auto& nd : nodes) {
    mix(&nd.axis, sizeof nd.axis);
    mix(&nd.cut, sizeof nd.cut);
    mix(nd.child, sizeof nd.child);
    mix(&nd.region, sizeof nd.region);
  }
  for (auto& r : regions) {
    mix(&r.box, sizeof r.box);
    mix(&r.cellBounds, sizeof r.cellBounds);
    mix(&r.globalCells, sizeof r.globalCells);
  }
  return h;
}

}  // namespace tetvr::partition
