// Threads inside each rank: at P = 1, 2, 3 ranks (the in-process transport)
// and either interleave, the image is the same bit for bit for 1, 2, 3, 4
// and 7 threads per rank, in orthographic and perspective views and with the
// camera inside the mesh (near-plane clipping), with early termination on;
// the threads together generate exactly the segments one thread does.
#include <gtest/gtest.h>

#include <cstring>
#include <mutex>

#include "comm/local_transport.hpp"
#include "scenes.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

struct ThreadCase {
  int ranks;
  Interleave interleave;
  int bandRows;  // 0: automatic
};

std::ostream& operator<<(std::ostream& os, const ThreadCase& c) {
  return os << c.ranks << " ranks, " << interleaveName(c.interleave) << ", band rows " << c.bandRows;
}

class Threads : public ::testing::TestWithParam<ThreadCase> {
 protected:
  static void SetUpTestSuite() {
    s_mesh = new TetMesh(generateWing(20000));
    const Bounds b = s_mesh->bounds();
    s_tf = new TransferFunction(defaultTransferFunction(s_mesh->scalarMin, s_mesh->scalarMax, b.diagonal()));
    s_tf->unitDistance = b.diagonal() / 30;
    s_cams = {presetCamera("+x", b, true), presetCamera("iso", b, false)};
    s_cams.push_back(test::insideCamera(b));
  }
  static void TearDownTestSuite() {
    delete s_mesh;
    delete s_tf;
  }
  // Renders every camera at `ranks` ranks of `threads` threads; rank 0's images and stats.
  static void render(const ThreadCase& c, int threads, std::vector<Image>& images, std::vector<FrameStats>& stats,
                     int& used) {
    RenderOptions o;
    o.width = 64, o.height = 57;  // bands that do not divide the height
    o.regions = 16;
    o.interleave = c.interleave;
    o.distribution = Distribution::RoundRobin;
    o.threads = threads;
    o.bandRows = c.bandRows;
    o.syncInterval = 200;       // several checkpoints per region
    o.earlyTermination = 0.9;  // runs turn opaque: early termination cuts
    images.assign(s_cams.size(), Image());
    stats.assign(s_cams.size(), FrameStats());
    std::mutex mu;
    comm::LocalGroup::run(c.ranks, [&](Transport& t) {
      const bool root = t.rank() == 0;
      Renderer r(root ? viewAsPart(*s_mesh) : MeshPart{}, o, &t);
      for (size_t i = 0; i < s_cams.size(); ++i) {
        FrameStats st;
        Image img = r.render(s_cams[i], *s_tf, &st);
        std::lock_guard lk(mu);
        if (root) images[i] = std::move(img), stats[i] = st, used = r.setupStats().threads;
      }
    });
  }
  static TetMesh* s_mesh;
  static TransferFunction* s_tf;
  static std::vector<Camera> s_cams;
};
TetMesh* Threads::s_mesh = nullptr;
TransferFunction* Threads::s_tf = nullptr;
std::vector<Camera> Threads::s_cams;

TEST_P(Threads, ImageDoesNotDependOnTheThreadCount) {
  const ThreadCase c = GetParam();
  std::vector<Image> want;
  std::vector<FrameStats> wantStats;
  int used = 0;
  render(c, 1, want, wantStats, used);
  ASSERT_EQ(used, 1);
  for (int T : {2, 3, 4, 7}) {
    std::vector<Image> got;
    std::vector<FrameStats> st;
    render(c, T, got, st, used);
    ASSERT_EQ(used, T);
    for (size_t i = 0; i < want.size(); ++i) {
      const std::string name = "threads_np" + std::to_string(c.ranks) + "_T" + std::to_string(T) + "_view" + std::to_string(i);
      ASSERT_EQ(got[i].rgba.size(), want[i].rgba.size());
      if (std::memcmp(got[i].rgba.data(), want[i].rgba.data(), want[i].rgba.size() * sizeof(float)) != 0)
        test::expectImagesClose(got[i], want[i], name, 0.0, 1e9);  // reports and saves the difference
      // The threads share the work exactly: every segment made once.
      EXPECT_EQ(st[i].totalSegments, wantStats[i].totalSegments) << name;
      ASSERT_EQ(st[i].threads.size(), size_t(T)) << name;
      uint64_t segments = 0, setups = 0;
      for (auto& ts : st[i].threads) segments += ts.segments, setups += ts.setups;
      EXPECT_EQ(segments, st[i].segments) << name;
      EXPECT_EQ(setups, st[i].setups) << name;
      // Cells spanning bands are set up by each thread that draws them.
      EXPECT_GE(st[i].setups, wantStats[i].setups) << name;
      EXPECT_EQ(st[i].setups - st[i].duplicatedSetups, wantStats[i].setups) << name;
      EXPECT_GE(st[i].threadImbalance, 1.0) << name;
    }
  }
  EXPECT_GT(wantStats[2].clippedCells, 0u) << "the inside camera clips cells";
  EXPECT_GT(wantStats[1].dropped, 0u) << "early termination cuts runs";
}

INSTANTIATE_TEST_SUITE_P(RanksAndInterleaves, Threads,
                         ::testing::Values(ThreadCase{1, Interleave::Scanline, 0}, ThreadCase{1, Interleave::Scanline, 3},
                                           ThreadCase{2, Interleave::Scanline, 0}, ThreadCase{2, Interleave::Pixel, 5},
                                           ThreadCase{3, Interleave::Scanline, 4}, ThreadCase{3, Interleave::Pixel, 0}),
                         [](const auto& p) {
                           return "np" + std::to_string(p.param.ranks) + "_" + interleaveName(p.param.interleave) +
                                  "_bands" + std::to_string(p.param.bandRows);
                         });

TEST(Cancel, AFlaggedRenderStopsAndTheNextOneIsWhole) {
  const TetMesh mesh = generateWing(20000);
  const Bounds b = mesh.bounds();
  const TransferFunction tf = defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal());
  const Camera cam = presetCamera("iso", b, false);
  for (int T : {1, 3}) {
    RenderOptions o;
    o.width = 64, o.height = 57, o.threads = T;
    Renderer r(mesh, o);
    const Image want = r.render(cam, tf);
    std::atomic<bool> stop{true};
    r.setCancelFlag(&stop);
    EXPECT_THROW(r.render(cam, tf), Cancelled) << T << " threads";
    stop = false;
    const Image again = r.render(cam, tf);
    EXPECT_EQ(std::memcmp(again.rgba.data(), want.rgba.data(), want.rgba.size() * sizeof(float)), 0) << T << " threads";
  }
}

TEST(ThreadOptions, OutOfRangeCountsAreInputErrors) {
  RenderOptions o;
  o.threads = -1;
  EXPECT_THROW(o.validate(), InputError);
  o.threads = 2000;
  EXPECT_THROW(o.validate(), InputError);
  o.threads = 0;
  o.bandRows = -3;
  EXPECT_THROW(o.validate(), InputError);
}

TEST(ThreadOptions, TetvrThreadsOverridesTheAffinity) {
  ::setenv("TETVR_THREADS", "3", 1);
  EXPECT_EQ(defaultThreadCount(), 3);
  ::setenv("TETVR_THREADS", "lots", 1);
  EXPECT_THROW(defaultThreadCount(), InputError);
  ::setenv("TETVR_THREADS", "0", 1);
  EXPECT_THROW(defaultThreadCount(), InputError);
  ::unsetenv("TETVR_THREADS");
  EXPECT_GE(defaultThreadCount(), 1);
}

}  // namespace
