// One frame, in stages:
//   project    every thread projects its share of the rank's nodes;
//   bin        (several threads) each thread takes 1/T of the visible cells
//              in visiting order, culls them and deals each to the threads
//              whose rows its screen box touches (every thread for a cell
//              crossing the near plane); so no thread walks every cell
//              (what that would cost: docs/parallel.md);
//   scan       each thread scan-converts the visible regions' cells for its
//              rows, merges its own pixels' segments and routes the others'
//              into its exchange, polling and meeting the checkpoints;
//   finish     each thread completes its exchange (termination);
//   composite  each thread composites its pixels into the rank's image part;
//   gather     rank 0 assembles the image; the counts are checked over ranks.
// The threads of a rank share its cells, nodes, k-d tree and projected nodes;
// each has its own rows, segment store, merge queues and exchange channel, so
// no segment crosses threads and no lock sits in the hot loop.
#pragma once
#include <vector>

#include "render/pixel_geometry.hpp"
#include "render/renderer_state.hpp"
#include "render/scan_converter.hpp"
#include "stats/timeline.hpp"
#include "transfer/preintegrator.hpp"

namespace tetvr::render {

class Frame {
 public:
  // `geometry`: this rank's surfaces (tetvr/surfaces.hpp), read during run().
  Frame(RendererState& r, const Camera& camera, const TransferFunction& tf, const FrameGeometry& geometry);
  // Runs every stage; the image on rank 0 (empty elsewhere).
  Image run(FrameStats& stats);

 private:
  // What one thread records (a cache line of its own: the counters are
  // written in the hot loop).
  struct alignas(128) Work {
    stats::Timeline tl;
    std::array<double, stats::kComponents> times{};
    ScanCounters counters;
    uint64_t binned = 0, binCulled = 0, binClipped = 0, binNative = 0;  // the cells this thread binned
    uint64_t binBehind = 0;  // of those, wholly behind the opaque surfaces
    uint64_t fragments = 0;  // surface fragments put in this thread's store
    uint64_t peakHeld = 0;
  };
  void project(int thread);
  void bin(int thread);
  void prepareLane(Lane& lane);
  void scan(Lane& lane, Work& w);
  void finish(Lane& lane, Work& w);
  void composite(Lane& lane, Work& w);
  void insertFragments(Lane& lane, Work& w);
  // Depth out (render/frame_depth.cpp): a second scan finds each pixel's
  // depth inside the segment where its opacity reaches the threshold.
  void depthOut(Image& img);
  Image gather(FrameStats& st);
  void collect(FrameStats& st);

  RendererState& m_r;
  const int m_W, m_H, m_P, m_me;
  view::ViewTransform m_view;
  transfer::PreIntegrator m_pre;
  const FrameGeometry& m_input;
  PixelGeometry m_geom;  // the frame's surfaces, every rank's (render/pixel_geometry.hpp)
  // Depth out: per owned pixel the run in which the opacity reaches the
  // threshold (entry, exit, opacity in front) and whether there is one.
  std::vector<float> m_window;
  SpanContext m_spans;
  ImagePartition m_part;  // this rank's pixels (all rows)
  std::vector<int> m_order;
  std::vector<int> m_visible;  // the regions in view order that may be visible
  uint64_t m_culledRegions = 0;
  std::vector<Work> m_work;
  stats::Timeline m_tl;  // the calling thread: start, the wait for the threads, the gather
  double m_lanesWall = 0;
};

}  // namespace tetvr::render
