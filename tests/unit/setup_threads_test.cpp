// The set-up (assembly, orientation, canonical node order, k-d tree) runs on
// all threads of a rank: its result (nodes, cells in region order, the
// tree) must be the same, byte for byte, at 1 and several threads, whether
// the renderer copies the caller's arrays or takes the mesh, one rank or
// three round robin. Independently of the code under test: every drawn
// cell is positively oriented, and the drawn cells are exactly the input's
// cells of non-zero volume (compared as sets of vertex coordinates).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <mutex>
#include <numeric>
#include <random>
#include <tuple>

#include "comm/local_transport.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"

using namespace tetvr;

namespace {

// Big enough for several chunks of the set-up's work (32768 cells) and
// several runs of its parallel sort.
constexpr size_t kCells = 200000;

struct Result {
  std::vector<Node> nodes;
  std::vector<Cell> cells;
  uint64_t tree = 0;
  uint64_t zeroVolume = 0, inverted = 0;
};

bool sameBytes(const Result& a, const Result& b) {
  return a.tree == b.tree && a.zeroVolume == b.zeroVolume && a.inverted == b.inverted &&
         a.nodes.size() == b.nodes.size() && a.cells.size() == b.cells.size() &&
         std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(Node)) == 0 &&
         std::memcmp(a.cells.data(), b.cells.data(), a.cells.size() * sizeof(Cell)) == 0;
}

Result resultOf(const Renderer& r) {
  return {r.localMesh().nodes, r.localMesh().cells, r.treeHash(), r.setupStats().zeroVolume, r.setupStats().inverted};
}

// The wing with its points shuffled (so the canonical order has to sort),
// every 7th cell inverted and every 101st made flat (a repeated vertex).
TetMesh awkwardWing() {
  TetMesh m = generateWing(kCells);
  std::vector<uint32_t> perm(m.nodes.size());
  std::iota(perm.begin(), perm.end(), 0u);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(7));
  std::vector<Node> nodes(m.nodes.size());
  for (size_t i = 0; i < perm.size(); ++i) nodes[perm[i]] = m.nodes[i];
  m.nodes = nodes;
  for (size_t c = 0; c < m.cells.size(); ++c) {
    for (uint32_t& v : m.cells[c].v) v = perm[v];
    if (c % 7 == 3) std::swap(m.cells[c].v[1], m.cells[c].v[2]);
    if (c % 101 == 5) m.cells[c].v[3] = m.cells[c].v[0];
  }
  return m;
}

using Key = std::array<float, 12>;
Key keyOf(const std::vector<Node>& nodes, const Cell& c) {
  std::array<std::array<float, 3>, 4> p;
  for (int k = 0; k < 4; ++k) p[k] = {nodes[c.v[k]].x, nodes[c.v[k]].y, nodes[c.v[k]].z};
  std::sort(p.begin(), p.end());
  Key key;
  for (int k = 0; k < 4; ++k) std::copy(p[k].begin(), p[k].end(), key.begin() + 3 * k);
  return key;
}

double volume6(const std::vector<Node>& n, const Cell& c) {
  auto d = [&](int k, int a) { return double((&n[c.v[k]].x)[a]) - double((&n[c.v[0]].x)[a]); };
  return d(1, 0) * (d(2, 1) * d(3, 2) - d(2, 2) * d(3, 1)) - d(1, 1) * (d(2, 0) * d(3, 2) - d(2, 2) * d(3, 0)) +
         d(1, 2) * (d(2, 0) * d(3, 1) - d(2, 1) * d(3, 0));
}

}  // namespace

TEST(SetupThreads, OneRankTheSameAtAnyThreadCount) {
  const TetMesh input = awkwardWing();
  MeshPart part = viewAsPart(input);
  part.order = NodeOrder::Coordinates;
  RenderOptions o;
  o.width = o.height = 16;
  o.regions = 37;
  std::vector<Result> got;
  for (int T : {1, 2, 3, 5}) {
    o.threads = T;
    Renderer r(part, o);
    ASSERT_EQ(r.setupStats().threads, T);
    got.push_back(resultOf(r));
    EXPECT_TRUE(sameBytes(got.front(), got.back())) << T << " threads against 1";
  }
  // Taking the mesh (no copy) gives the same set-up as copying it.
  for (int T : {1, 4}) {
    o.threads = T;
    TetMesh given = input;
    MeshPart view = viewAsPart(given);
    view.order = NodeOrder::Coordinates;
    Renderer r(std::move(given), o, nullptr, &view);
    EXPECT_TRUE(r.setupStats().tookMesh);
    EXPECT_TRUE(given.cells.empty() && given.nodes.empty());
    EXPECT_TRUE(sameBytes(got.front(), resultOf(r))) << "taken, " << T << " threads";
  }

  // Independently: every drawn cell is positive, and they are the input's
  // cells of non-zero volume.
  const Result& res = got.front();
  std::vector<Key> want, have;
  for (const Cell& c : input.cells)
    if (std::fabs(volume6(input.nodes, c)) > 0) want.push_back(keyOf(input.nodes, c));
  for (const Cell& c : res.cells) {
    ASSERT_GT(volume6(res.nodes, c), 0.0);
    have.push_back(keyOf(res.nodes, c));
  }
  std::sort(want.begin(), want.end());
  std::sort(have.begin(), have.end());
  EXPECT_EQ(res.zeroVolume, input.cells.size() - want.size());
  EXPECT_GT(res.inverted, input.cells.size() / 8);
  EXPECT_TRUE(want == have) << want.size() << " cells of non-zero volume, " << have.size() << " drawn";
  // The nodes are in canonical (coordinate) order.
  EXPECT_TRUE(std::is_sorted(res.nodes.begin(), res.nodes.end(), [](const Node& a, const Node& b) {
    return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z);
  }));
}

TEST(SetupThreads, RoundRobinOverThreeRanksTheSameAtAnyThreadCount) {
  const TetMesh input = awkwardWing();
  auto run = [&](int T) {
    std::vector<Result> ranks(3);
    std::mutex mu;
    comm::LocalGroup::run(3, [&](Transport& t) {
      RenderOptions o;
      o.width = o.height = 16;
      o.threads = T;
      o.distribution = Distribution::RoundRobin;
      Renderer r(t.rank() == 0 ? viewAsPart(input) : MeshPart{}, o, &t);
      std::lock_guard lk(mu);
      ranks[size_t(t.rank())] = resultOf(r);
    });
    return ranks;
  };
  const std::vector<Result> one = run(1), four = run(4);
  size_t cells = 0;
  for (int r = 0; r < 3; ++r) {
    EXPECT_TRUE(sameBytes(one[size_t(r)], four[size_t(r)])) << "rank " << r;
    EXPECT_EQ(one[size_t(r)].tree, one[0].tree) << "every rank has the same tree";
    cells += one[size_t(r)].cells.size();
  }
  EXPECT_EQ(cells + one[0].zeroVolume, input.cells.size());
}
