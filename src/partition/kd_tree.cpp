#include "partition/kd_tree.hpp"

#include <algorithm>
#include <cstring>
#include <functional>

namespace tetvr::partition {

KdTree buildKdTree(TetMesh& mesh, int nregions, Transport& comm, const std::vector<uint64_t>& cellIds) {
  if (nregions < 1) throw InputError("regions must be at least 1");
  const size_t n = mesh.cells.size();
  // A cell's centroid: the mean of its node slots (a tetrahedron's four).
  std::vector<float> centroid(n * 3);
  Bounds local;  // the root box: the global bounds of all nodes used
  for (size_t c = 0; c < n; ++c) {
    uint32_t v[8];
    const int k = mesh.cellNodes(c, v);
    for (int a = 0; a < 3; ++a) {
      double s = 0;
      for (int i = 0; i < k; ++i) s += (&mesh.nodes[v[i]].x)[a];
      centroid[3 * c + size_t(a)] = float(s / k);
    }
    for (int i = 0; i < k; ++i) local.extend(Vec3(mesh.nodes[v[i]].x, mesh.nodes[v[i]].y, mesh.nodes[v[i]].z));
  }
  double lo[3] = {local.lo.x, local.lo.y, local.lo.z}, hi[3] = {local.hi.x, local.hi.y, local.hi.z};
  comm.allreduceMin(lo);
  comm.allreduceMax(hi);

  KdTree tree;
  std::vector<std::vector<uint32_t>> members(1);
  members[0].resize(n);
  for (size_t c = 0; c < n; ++c) members[0][c] = uint32_t(c);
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
    double proposal[2] = {0, 0};
    if (!mem.empty()) {
      std::vector<float> vals(mem.size());
      for (size_t i = 0; i < mem.size(); ++i) vals[i] = centroid[3 * mem[i] + size_t(axis)];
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
    std::vector<uint32_t> left, right;
    for (uint32_t c : mem) (centroid[3 * c + size_t(axis)] < cut ? left : right).push_back(c);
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

  // Reorder this rank's cells region by region; agree on the true bounds and
  // on the range of global cell ids (local cell c is global c P + rank).
  const size_t R = tree.regions.size();
  const uint64_t P = uint64_t(comm.size()), me = uint64_t(comm.rank());
  auto globalId = [&](uint32_t c) { return cellIds.empty() ? uint64_t(c) * P + me : cellIds[c]; };
  std::vector<Cell> cells;
  cells.reserve(n);
  std::vector<uint8_t> types;
  std::vector<CellTail> tails;
  if (mesh.mixed()) types.reserve(n), tails.reserve(n);
  std::vector<float> values;
  values.reserve(mesh.cellScalars.size());
  tree.cellOrder.reserve(n);
  std::vector<double> bnd(8 * R);
  for (size_t r = 0; r < R; ++r) {
    KdRegion& reg = tree.regions[r];
    // A region's cells in global id order: the serial visiting order, which
    // the ordered merge relies on (each rank's segments come in that order).
    auto& mem = members[r];
    auto byId = [&](uint32_t a, uint32_t b) { return globalId(a) < globalId(b); };
    if (!std::is_sorted(mem.begin(), mem.end(), byId)) std::sort(mem.begin(), mem.end(), byId);
    reg.begin = uint32_t(cells.size());
    Bounds b;
    double idLo = 1e300, idHi = -1e300;
    for (uint32_t c : members[r]) {
      cells.push_back(mesh.cells[c]);
      if (mesh.mixed()) types.push_back(mesh.cellTypes[c]), tails.push_back(mesh.cellTail[c]);
      tree.cellOrder.push_back(c);
      if (!mesh.cellScalars.empty()) values.push_back(mesh.cellScalars[c]);
      idLo = std::min(idLo, double(globalId(c)));
      idHi = std::max(idHi, double(globalId(c)));
      uint32_t v[8];
      const int k = mesh.cellNodes(c, v);
      for (int i = 0; i < k; ++i) b.extend(Vec3(mesh.nodes[v[i]].x, mesh.nodes[v[i]].y, mesh.nodes[v[i]].z));
    }
    reg.end = uint32_t(cells.size());
    for (int a = 0; a < 3; ++a) {
      bnd[8 * r + size_t(a)] = b.lo[a];
      bnd[8 * r + 3 + size_t(a)] = -b.hi[a];
    }
    const bool any = !members[r].empty();
    bnd[8 * r + 6] = any ? idLo : 1e300;
    bnd[8 * r + 7] = any ? -idHi : 1e300;
  }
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
      for (size_t i = 0; i < members[r].size(); ++i)
        tree.cellPlace[reg.begin + i] = uint32_t((double(globalId(members[r][i])) - g0) * scale);
    }
  }
  mesh.cells = std::move(cells);
  if (mesh.mixed()) mesh.cellTypes = std::move(types), mesh.cellTail = std::move(tails);
  if (!mesh.cellScalars.empty()) mesh.cellScalars = std::move(values);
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
