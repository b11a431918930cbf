// Distributed equals serial: run under mpiexec at any P. Rank 0 renders every
// scene with a single-process renderer; all ranks then render the same scenes
// from the round-robin distribution with many exchange settings, and every
// image must equal the single-rank one within 1e-5, and the float64 reference
// integrator's within 0.01 (PSNR >= 50 dB). Also checks that the k-d tree is
// identical on all ranks, that no segment is lost, that the components tile
// each frame and that the scale model predicts every rank's counters.
// GoogleTest under MPI (mpi_gtest_main.hpp): one test per scene and
// exchange setting.
//   tetvr_mpi_check [--gtest_filter=Settings/*|Stress/*] [--threads T]
//     Stress/*: buffer depth 1, random delays, an extreme hot spot, P > image rows
//     --threads: T threads per rank (default 1); the scale model then predicts
//                each thread's cell set-ups and segments too
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "delay_transport.hpp"
#include "mpi/mpi_gtest_main.hpp"
#include "reference/reference_integrator.hpp"
#include "scenes.hpp"
#include "stats/frame_report.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/mpi.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/scale_model.hpp"

using namespace tetvr;

namespace {

struct Settings {
  const char* interleave;
  int depth, poll, regions;
  double delayUs;
  int sync = 1000;  // cells per rank between checkpoints (0: none)
};

struct Case {
  const char* scene;  // "post" (a real dataset) or "wing" (generated, non-convex: holes, a camera inside)
  Settings st;
  bool stress;
  bool reference;  // also against the float64 reference integrator (the first setting of each scene)
};

std::ostream& operator<<(std::ostream& os, const Case& c) {
  return os << c.scene << " " << c.st.interleave << " depth " << c.st.depth << " poll " << c.st.poll << " regions "
            << c.st.regions << " delay " << c.st.delayUs << " us sync " << c.st.sync;
}

// --threads T: threads per rank (default 1).
int threadsPerRank() {
  for (int i = 1; i + 1 < test::argCount(); ++i)
    if (std::strcmp(test::arg(i), "--threads") == 0) return std::atoi(test::arg(i + 1));
  return 1;
}

// Rank 0's meshes (for the serial reference), read once; the renderer deals them out round robin.
const TetMesh& sceneMesh(const std::string& name) {
  static TetMesh post, wing;
  static bool loaded = false;
  if (!loaded && test::world().rank() == 0) {
    post = loadTetMesh(std::string(TETVR_DATA) + "/vtk_post_small/post.vtk", {});
    wing = generateWing(20000);
  }
  loaded = true;
  return name == "post" ? post : wing;
}

std::vector<Case> cases(bool stress) {
  const std::vector<Settings> settings =
      stress ? std::vector<Settings>{{"scanline", 1, 1, 64, 30, 1}, {"pixel", 1, 4, 7, 30, 0}, {"scanline", 3, 64, 64, 100, 5}}
             : std::vector<Settings>{{"scanline", 400, 4, 64, 0, 0}, {"pixel", 1, 1, 7, 0, 1},   {"scanline", 25, 64, 1, 0, 7},
                                     {"pixel", 400, 64, 64, 0},      {"scanline", 1, 4, 7, 0, 0}, {"pixel", 25, 1, 1, 0, 3}};
  std::vector<Case> out;
  for (const char* scene : {"post", "wing"})
    for (const Settings& st : settings) out.push_back({scene, st, stress, &st == &settings.front()});
  return out;
}

std::string caseName(const ::testing::TestParamInfo<Case>& i) {
  const Settings& st = i.param.st;
  return std::string(i.param.scene) + "_" + st.interleave + "_depth" + std::to_string(st.depth) + "_poll" +
         std::to_string(st.poll) + "_regions" + std::to_string(st.regions) + "_delay" + std::to_string(int(st.delayUs)) +
         "_sync" + std::to_string(st.sync);
}

TransferFunction tfFor(const TetMesh& m) {
  TransferFunction tf = defaultTransferFunction(m.scalarMin, m.scalarMax, m.bounds().diagonal());
  double lo = m.scalarMin, w = m.scalarMax - m.scalarMin;
  tf.opacity = {{lo, 0.05}, {lo + 0.4 * w, 0.6}, {lo + 0.6 * w, 0.1}, {lo + w, 0.8}};
  tf.unitDistance = m.bounds().diagonal() / 8;
  return tf;
}

}  // namespace


class DistributedImage : public ::testing::TestWithParam<Case> {};

// Every check names its case; collective calls are the same on every rank
// whatever fails (EXPECT only, no early return).
TEST_P(DistributedImage, EqualsTheSingleRankImageAndTheModel) {
  const Case& c = GetParam();
  Transport& comm = test::world();
  const bool root = comm.rank() == 0;
  const bool stress = c.stress;
  const Settings& st = c.st;
  const int threads = threadsPerRank();
  struct {
    std::string name;
    const TetMesh& mesh;
  } sc{c.scene, sceneMesh(c.scene)};
  RenderOptions o;
  o.width = stress ? 48 : 64;
  o.height = stress ? 3 : 56;  // stress: fewer rows than ranks, a hot spot on a few rows
  o.regions = st.regions;
  o.interleave = parseInterleave(st.interleave);
  o.bufferDepth = st.depth;
  o.pollInterval = st.poll;
  o.syncInterval = st.sync;
  o.earlyTermination = 1.0;
  o.distribution = Distribution::RoundRobin;
  o.threads = threads;
  test::DelayTransport delayed(comm, st.delayUs, 1);
  Renderer dr(sc.mesh, o, &delayed);
  const SetupStats& ss = dr.setupStats();
  EXPECT_LE(ss.bytesReceived, 80 * ss.cells + 80) << "at most 80 bytes per cell moved (" << ss.bytesReceived << " for "
                                                  << ss.cells << ")";
  // The tree is identical on every rank.
  double h = double(dr.treeHash() % (uint64_t(1) << 52));
  auto hashes = comm.gather(std::span<const double>(&h, 1), 0);
  if (root) {
    for (double x : hashes) EXPECT_EQ(x, h) << "k-d tree differs between ranks";
  }
  Bounds b = dr.bounds();
  std::vector<std::pair<std::string, Camera>> cams = {{"+x.ortho", presetCamera("+x", b, true)},
                                                      {"iso.persp", presetCamera("iso", b, false)}};
  Camera zoom = presetCamera("-z", b, false);
  zoom.focalPoint = b.lo + 0.3 * (b.hi - b.lo);
  zoom.zoom(4.0);
  cams.push_back({"zoom.persp", zoom});
  cams.push_back({"inside.persp", test::insideCamera(b)});
  const TransferFunction tf = parseTransferFunction(comm.broadcastString(root ? tfFor(sc.mesh).toJson().dump() : "", 0), "tf");
  for (auto& [cname, cam] : cams) {
    SCOPED_TRACE(cname);
    FrameStats fs;
    Image img = dr.render(cam, tf, &fs);
    // The eleven components tile the frame; the counters obey the invariants.
    const double sum = fs.times.sum();
    // (With a buffer depth of 1, or a poll after every cell, the timers'
    // own cost, which is subtracted, can pass 2% of these tiny frames:
    // not checked there.)
    if (st.depth >= 25 && st.poll >= 4) {
      EXPECT_NEAR(sum, fs.seconds, 0.02 * fs.seconds + 2e-4) << "components vs wall";
    }
    EXPECT_EQ(fs.received, fs.merges + fs.dropped + fs.composited) << "merged + dropped + composited";
    // The scale model predicts every rank's counters exactly.
    EXPECT_EQ(fs.threads.size(), size_t(threads)) << "threads per rank";
    const size_t packedSize = stats::packedFrameStatsSize(fs.threads.size());
    std::vector<double> packed(packedSize);
    stats::packFrameStats(fs, packed.data());
    auto all = comm.gather(packed, 0);
    if (root) {
      ScaleModel model(sc.mesh, cam, tf, o.width, o.height);
      auto pred = model.predict(comm.size(), parseInterleave(st.interleave), st.depth, threads);
      for (int r = 0; r < comm.size(); ++r) {
        FrameStats m = stats::unpackFrameStats(&all[size_t(r) * packedSize], fs.threads.size());
        for (size_t t = 0; t < m.threads.size(); ++t) {
          const auto& p = pred.perThread[size_t(r) * m.threads.size() + t];
          EXPECT_EQ(m.threads[t].setups, p.setups) << "simulate: rank " << r << " thread " << t << " set-ups";
          EXPECT_EQ(m.threads[t].segments, p.segments) << "simulate: rank " << r << " thread " << t << " segments";
        }
        const auto& q = pred.perRank[size_t(r)];
        EXPECT_EQ(m.segments, q.segments) << "simulate: rank " << r << " segments generated";
        EXPECT_EQ(m.received, q.mergedIn) << "simulate: rank " << r << " segments merged in";
        EXPECT_EQ(m.segmentsSent, q.sent) << "simulate: rank " << r << " segments sent";
        EXPECT_EQ(m.messagesSent, q.messages) << "simulate: rank " << r << " messages";
      }
    }
    if (!root) continue;
    // The single-rank image of the same scene.
    RenderOptions so = o;
    so.regions = 64;
    Renderer serial(sc.mesh, so, nullptr);
    Image ref = serial.render(cam, tf);
    ImageDiff d = diffImages(img, ref);
    EXPECT_LE(d.maxAbs, 1e-5) << "P=" << comm.size() << ": against the single-rank image";
    EXPECT_EQ(fs.totalSent, fs.totalReceived) << "segments lost";
    // ... and both against the independent float64 reference (once per view and scene).
    if (c.reference) {
      Image want = test::referenceRender(sc.mesh, cam, tf, o.width, o.height);
      ImageDiff dr2 = diffImages(img, want);
      EXPECT_LE(dr2.maxAbs, 5e-5) << "against the float64 reference (PSNR " << dr2.psnr << ")";
      EXPECT_GE(dr2.psnr, 100) << "against the float64 reference (max " << dr2.maxAbs << ")";
    }
    double cover = 0;
    for (size_t i = 3; i < ref.rgba.size(); i += 4) cover += ref.rgba[i] > 0;
    EXPECT_GT(cover, 0) << "empty reference image";
  }
}

INSTANTIATE_TEST_SUITE_P(Settings, DistributedImage, ::testing::ValuesIn(cases(false)), caseName);
INSTANTIATE_TEST_SUITE_P(Stress, DistributedImage, ::testing::ValuesIn(cases(true)), caseName);

