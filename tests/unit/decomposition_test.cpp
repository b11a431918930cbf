// Any decomposition, the same image: P = 1..5 ranks (threads with the
// in-process transport) each hand the renderer their own cells, split in
// slabs, at random, round robin, or all on one rank, with and without global
// node ids, kept as given or dealt round robin. Every image must match the
// single-process image within 1e-6 (bit for bit where the vertex order and
// the cells' order are those of the single process), and setScalars must
// give the image of a renderer built with the new values.
#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>
#include <random>

#include "comm/local_transport.hpp"
#include "scenes.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

enum class Split { Slabs, Random, RoundRobin, OneRank };
const char* splitName(Split s) {
  return s == Split::Slabs ? "slabs" : s == Split::Random ? "random" : s == Split::RoundRobin ? "roundrobin" : "onerank";
}

// One rank's cells as the caller would hold them: its own points (the ones
// its cells use, duplicated on interfaces), local indices, optional ids.
struct OwnedPart {
  std::vector<double> xyz, s;
  std::vector<int64_t> tets, ids;
  MeshPart view(bool withIds) const {
    MeshPart p;
    p.points = ArrayView::of<double>(xyz, 3);
    p.tets = ArrayView::of<int64_t>(tets, 4);
    p.pointScalars = ArrayView::of<double>(s);
    if (withIds) p.globalNodeIds = ArrayView::of<int64_t>(ids);
    p.field = "mach";
    return p;
  }
};

std::vector<OwnedPart> splitMesh(const TetMesh& m, int P, Split how) {
  const size_t n = m.cells.size();
  std::vector<int> owner(n);
  std::mt19937 rng(7);
  std::vector<std::pair<float, size_t>> byX;
  for (size_t c = 0; c < n; ++c) byX.push_back({m.nodes[m.cells[c].v[0]].x, c});
  std::sort(byX.begin(), byX.end());
  for (size_t i = 0; i < n; ++i) {
    switch (how) {
      case Split::Slabs: owner[byX[i].second] = int(i * size_t(P) / n); break;
      case Split::Random: owner[i] = int(rng() % unsigned(P)); break;
      case Split::RoundRobin: owner[i] = int(i % size_t(P)); break;
      case Split::OneRank: owner[i] = P - 1; break;
    }
  }
  std::vector<OwnedPart> parts(static_cast<size_t>(P));
  std::vector<int64_t> local(m.nodes.size());
  for (int r = 0; r < P; ++r) {
    std::fill(local.begin(), local.end(), -1);
    OwnedPart& p = parts[size_t(r)];
    // Points in a shuffled local order: the canonical order must not depend on it.
    std::vector<size_t> used;
    for (size_t c = 0; c < n; ++c)
      if (owner[c] == r)
        for (uint32_t v : m.cells[c].v)
          if (local[v] < 0) local[v] = 0, used.push_back(v);
    std::shuffle(used.begin(), used.end(), rng);
    for (size_t i = 0; i < used.size(); ++i) {
      local[used[i]] = int64_t(i);
      const Node& nd = m.nodes[used[i]];
      p.xyz.insert(p.xyz.end(), {double(nd.x), double(nd.y), double(nd.z)});
      p.s.push_back(nd.s);
      p.ids.push_back(int64_t(used[i]));
    }
    for (size_t c = 0; c < n; ++c)
      if (owner[c] == r)
        for (uint32_t v : m.cells[c].v) p.tets.push_back(local[v]);
  }
  return parts;
}

struct Case {
  int ranks;
  Split split;
  bool ids;
  Distribution distribution;
};
std::string caseName(const ::testing::TestParamInfo<Case>& i) {
  return std::string(splitName(i.param.split)) + "_np" + std::to_string(i.param.ranks) + (i.param.ids ? "_ids" : "_coords") +
         (i.param.distribution == Distribution::AsGiven ? "_asgiven" : "_roundrobin");
}

class Decomposition : public ::testing::TestWithParam<Case> {
 protected:
  static void SetUpTestSuite() {
    s_mesh = new TetMesh(generateWing(20000));
    s_opt.width = 64, s_opt.height = 56, s_opt.earlyTermination = 1.0, s_opt.regions = 16;
    const Bounds b = s_mesh->bounds();
    s_tf = new TransferFunction(defaultTransferFunction(s_mesh->scalarMin, s_mesh->scalarMax, b.diagonal()));
    s_tf->unitDistance = b.diagonal() / 8;
    s_cams = {presetCamera("+x", b, true), presetCamera("iso", b, false)};
    s_cams.push_back(test::insideCamera(b));
  }
  static void TearDownTestSuite() {
    delete s_mesh;
    delete s_tf;
  }
  static TetMesh* s_mesh;
  static TransferFunction* s_tf;
  static RenderOptions s_opt;
  static std::vector<Camera> s_cams;
};
TetMesh* Decomposition::s_mesh = nullptr;
TransferFunction* Decomposition::s_tf = nullptr;
RenderOptions Decomposition::s_opt;
std::vector<Camera> Decomposition::s_cams;

}  // namespace

TEST_P(Decomposition, ImageDoesNotDependOnTheSplit) {
  const Case c = GetParam();
  Renderer serial(*s_mesh, s_opt);
  std::vector<Image> want;
  for (auto& cam : s_cams) want.push_back(serial.render(cam, *s_tf));
  // New values (a time step): the reference is a fresh renderer.
  TetMesh next = *s_mesh;
  for (auto& nd : next.nodes) nd.s = s_mesh->scalarMin + (s_mesh->scalarMax - s_mesh->scalarMin) * (0.5f + 0.5f * std::sin(7 * nd.x));
  Renderer serialNext(next, s_opt);
  Image wantNext = serialNext.render(s_cams[1], *s_tf);

  auto parts = splitMesh(*s_mesh, c.ranks, c.split);
  std::vector<Image> got(s_cams.size());
  Image gotNext;
  RenderOptions o = s_opt;
  o.distribution = c.distribution;
  comm::LocalGroup::run(c.ranks, [&](Transport& t) {
    OwnedPart& mine = parts[size_t(t.rank())];
    Renderer r(mine.view(c.ids), o, &t);
    for (size_t i = 0; i < s_cams.size(); ++i) {
      Image img = r.render(s_cams[i], *s_tf);
      if (t.rank() == 0) got[i] = std::move(img);
    }
    // setScalars: the same cells, the values of `next` at the caller's points.
    std::vector<double> s(mine.s.size());
    for (size_t i = 0; i < s.size(); ++i) s[i] = next.nodes[size_t(mine.ids[i])].s;
    MeshPart values;
    values.pointScalars = ArrayView::of<double>(s);
    r.setScalars(values);
    Image img = r.render(s_cams[1], *s_tf);
    if (t.rank() == 0) gotNext = std::move(img);
  });
  const std::string name = caseName({c, 0});
  for (size_t i = 0; i < s_cams.size(); ++i) {
    test::expectImagesClose(got[i], want[i], name + ".view" + std::to_string(i), 1e-6, 100);
    // Bit for bit where nothing differs from the single process: one rank,
    // ids in the file's order, the cells in their order.
    if (c.ranks == 1 && c.ids) {
      EXPECT_EQ(got[i].rgba, want[i].rgba) << name << " view " << i;
    }
  }
  test::expectImagesClose(gotNext, wantNext, name + ".setScalars", 1e-6, 100);
}

INSTANTIATE_TEST_SUITE_P(
    Splits, Decomposition,
    ::testing::Values(Case{1, Split::OneRank, true, Distribution::AsGiven}, Case{1, Split::OneRank, false, Distribution::AsGiven},
                      Case{2, Split::Slabs, true, Distribution::AsGiven}, Case{2, Split::Slabs, false, Distribution::AsGiven},
                      Case{3, Split::Random, false, Distribution::AsGiven}, Case{3, Split::Random, true, Distribution::RoundRobin},
                      Case{4, Split::RoundRobin, true, Distribution::AsGiven}, Case{4, Split::Slabs, false, Distribution::RoundRobin},
                      Case{5, Split::OneRank, true, Distribution::AsGiven}, Case{5, Split::OneRank, false, Distribution::RoundRobin},
                      Case{5, Split::Random, true, Distribution::AsGiven}, Case{5, Split::Slabs, false, Distribution::AsGiven}),
    caseName);

// Bad parts: every rank fails with the failing rank's message, none hangs.
TEST(DecompositionInput, BadPartsFailOnEveryRank) {
  const TetMesh m = generateWing(10000);
  for (int bad = 0; bad < 3; ++bad) {
    auto parts = splitMesh(m, 3, Split::Slabs);
    if (bad == 0) parts[1].xyz[4] = std::nan("");
    if (bad == 1) parts[2].tets[7] = int64_t(parts[2].xyz.size());  // out of range
    if (bad == 2) parts[0].s.pop_back();
    std::mutex mu;
    std::vector<std::string> errors;
    comm::LocalGroup::run(3, [&](Transport& t) {
      try {
        Renderer r(parts[size_t(t.rank())].view(true), RenderOptions{}, &t);
        ADD_FAILURE() << "a bad part was accepted";
      } catch (const InputError& e) {
        std::lock_guard lk(mu);
        errors.push_back(e.what());
      }
    });
    ASSERT_EQ(errors.size(), 3u) << "every rank must fail";
    const char* want[] = {"rank 1: point 1 has a non-finite", "rank 2: tetrahedron 1 uses point", "rank 0: point scalars"};
    for (auto& e : errors) EXPECT_NE(e.find(want[bad]), std::string::npos) << e;
  }
}
