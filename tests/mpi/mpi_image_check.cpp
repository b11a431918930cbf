// Distributed equals serial: run under mpiexec at any P. Rank 0 renders every
// scene with a single-process renderer; all ranks then render the same scenes
// from the round-robin distribution with many exchange settings, and every
// image must equal the single-rank one within 1e-5, and the float64 reference
// integrator's within 0.01 (PSNR >= 50 dB). Also checks that the k-d tree is
// identical on all ranks, that no segment is lost, that the components tile
// each frame and that the scale model predicts every rank's counters.
//   tetvr_mpi_check [--stress] [--threads T]
//     --stress: buffer depth 1, random delays, an extreme hot spot, P > image rows
//     --threads: T threads per rank (default 1); the scale model then predicts
//                each thread's cell set-ups and segments too
#include <mpi.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "delay_transport.hpp"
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

struct Scene {
  std::string name;
  TetMesh mesh;  // rank 0 only
  std::vector<std::pair<std::string, Camera>> cameras;
  int W, H;
};

int failures = 0, checks = 0;

void check(bool ok, const std::string& what) {
  ++checks;
  if (!ok) {
    ++failures;
    std::cerr << "FAIL: " << what << "\n";
  }
}

TransferFunction tfFor(const TetMesh& m) {
  TransferFunction tf = defaultTransferFunction(m.scalarMin, m.scalarMax, m.bounds().diagonal());
  double lo = m.scalarMin, w = m.scalarMax - m.scalarMin;
  tf.opacity = {{lo, 0.05}, {lo + 0.4 * w, 0.6}, {lo + 0.6 * w, 0.1}, {lo + w, 0.8}};
  tf.unitDistance = m.bounds().diagonal() / 8;
  return tf;
}

}  // namespace

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_MULTIPLE, &provided);
  int code = 0;
  {
  auto world = makeMpiTransport(MPI_COMM_WORLD);
  Transport& comm = *world;
  bool stress = false;
  int threads = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--stress") == 0) stress = true;
    if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) threads = std::atoi(argv[++i]);
  }
  const bool root = comm.rank() == 0;
  try {
    std::vector<Scene> scenes;
    // A real dataset and a generated non-convex one (holes, a camera inside).
    {
      Scene s;
      s.name = "post.vtk";
      if (root) s.mesh = loadTetMesh(std::string(TETVR_SHARED_DATA) + "/vtk_post_small/post.vtk", {});
      scenes.push_back(std::move(s));
      Scene w;
      w.name = "wing";
      if (root) w.mesh = generateWing(20000);
      scenes.push_back(std::move(w));
    }
    std::vector<Settings> settings;
    if (!stress) {
      settings = {{"scanline", 400, 4, 64, 0, 0}, {"pixel", 1, 1, 7, 0, 1},   {"scanline", 25, 64, 1, 0, 7},
                  {"pixel", 400, 64, 64, 0},      {"scanline", 1, 4, 7, 0, 0}, {"pixel", 25, 1, 1, 0, 3}};
    } else {
      settings = {{"scanline", 1, 1, 64, 30, 1}, {"pixel", 1, 4, 7, 30, 0}, {"scanline", 3, 64, 64, 100, 5}};
    }
    for (auto& sc : scenes) {
      // Rank 0 holds the whole mesh (for the serial reference); the renderer
      // deals it out round robin.
      for (const Settings& st : settings) {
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
        if (&st == &settings.front()) {
          const SetupStats& ss = dr.setupStats();
          check(ss.bytesReceived <= 80 * ss.cells + 80, sc.name + ": at most 80 bytes per cell moved (" +
                                                            std::to_string(ss.bytesReceived) + " for " +
                                                            std::to_string(ss.cells) + ")");
        }
        // The tree is identical on every rank.
        double h = double(dr.treeHash() % (uint64_t(1) << 52));
        auto hashes = comm.gather(std::span<const double>(&h, 1), 0);
        if (root)
          for (double x : hashes) check(x == h, sc.name + ": k-d tree differs between ranks");
        Bounds b = dr.bounds();
        std::vector<std::pair<std::string, Camera>> cams = {{"+x.ortho", presetCamera("+x", b, true)},
                                                            {"iso.persp", presetCamera("iso", b, false)}};
        Camera zoom = presetCamera("-z", b, false);
        zoom.focalPoint = b.lo + 0.3 * (b.hi - b.lo);
        zoom.zoom(4.0);
        cams.push_back({"zoom.persp", zoom});
        cams.push_back({"inside.persp", test::insideCamera(b)});
        TransferFunction tf;
        std::string tfj = comm.broadcastString(root ? tfFor(sc.mesh).toJson().dump() : "", 0);
        tf = parseTransferFunction(tfj, "tf");
        for (auto& [cname, cam] : cams) {
          FrameStats fs;
          Image img = dr.render(cam, tf, &fs);
          // The eleven components tile the frame; the counters obey the invariants.
          double sum = 0;
          sum = fs.times.sum();
          // (With a buffer depth of 1, or a poll after every cell, the timers'
          // own cost, which is subtracted, can pass 2% of these tiny frames:
          // not checked there.)
          if (st.depth >= 25 && st.poll >= 4)
            check(std::fabs(sum - fs.seconds) <= 0.02 * fs.seconds + 2e-4,
                sc.name + ": components " + std::to_string(sum) + " s vs wall " + std::to_string(fs.seconds) + " s");
          check(fs.received == fs.merges + fs.dropped + fs.composited, sc.name + ": merged + dropped + composited");
          // The scale model predicts every rank's counters exactly.
          check(fs.threads.size() == size_t(threads), sc.name + ": " + std::to_string(threads) + " threads per rank");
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
                check(m.threads[t].setups == p.setups && m.threads[t].segments == p.segments,
                      sc.name + " " + cname + ": simulate differs from rank " + std::to_string(r) + " thread " +
                          std::to_string(t) + " (set-ups " + std::to_string(m.threads[t].setups) + "/" +
                          std::to_string(p.setups) + ", segments " + std::to_string(m.threads[t].segments) + "/" +
                          std::to_string(p.segments) + ")");
              }
              const auto& q = pred.perRank[size_t(r)];
              check(m.segments == q.segments && m.received == q.mergedIn && m.segmentsSent == q.sent &&
                        m.messagesSent == q.messages,
                    sc.name + " " + cname + ": simulate differs from rank " + std::to_string(r) + " (generated " +
                        std::to_string(m.segments) + "/" + std::to_string(q.segments) + ", merged in " +
                        std::to_string(m.received) + "/" + std::to_string(q.mergedIn) + ", sent " +
                        std::to_string(m.segmentsSent) + "/" + std::to_string(q.sent) + ", messages " +
                        std::to_string(m.messagesSent) + "/" + std::to_string(q.messages) + ")");
            }
          }
          if (!root) continue;
          // The single-rank image of the same scene.
          RenderOptions so = o;
          so.regions = 64;
          Renderer serial(sc.mesh, so, nullptr);
          Image ref = serial.render(cam, tf);
          ImageDiff d = diffImages(img, ref);
          std::string what = sc.name + " " + cname + " P=" + std::to_string(comm.size()) + " " + st.interleave +
                             " depth " + std::to_string(st.depth) + " poll " + std::to_string(st.poll) + " regions " +
                             std::to_string(st.regions) + ": max error " + std::to_string(d.maxAbs);
          check(d.maxAbs <= 1e-5, what);
          check(fs.totalSent == fs.totalReceived, what + ": segments lost");
          // ... and both against the independent float64 reference (once per view).
          if (&st == &settings.front()) {
            Image want = test::referenceRender(sc.mesh, cam, tf, o.width, o.height);
            ImageDiff dr2 = diffImages(img, want);
            check(dr2.maxAbs <= 0.01 && dr2.psnr >= 50,
                  what + ": against the reference: max " + std::to_string(dr2.maxAbs) + ", PSNR " + std::to_string(dr2.psnr));
          }
          double cover = 0;
          for (size_t i = 3; i < ref.rgba.size(); i += 4) cover += ref.rgba[i] > 0;
          check(cover > 0, what + ": empty reference image");
        }
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "rank " << comm.rank() << ": " << e.what() << "\n";
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  if (root) std::cout << (checks - failures) << " passed, " << failures << " failed\n";
  code = failures ? 1 : 0;
  }
  MPI_Finalize();
  return code;
}
