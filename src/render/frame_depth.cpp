// Depth out (FrameGeometry::depthOutOpacity): the distance along each
// pixel's ray at which its accumulated opacity first reaches the threshold,
// solved inside the segment where that happens, not at a run's end.
//
// The merge keeps merged runs, not the segments inside them, so the frame
// finds the depth in two steps:
//   1. compositing (Frame::composite) records, per pixel, the run in which
//      the opacity reaches the threshold and the opacity in front of it;
//      the runs of every pixel go to every rank (one reduction);
//   2. every rank scans its cells again with each ray stopped at its run's
//      end (so what lies behind is culled, and cells behind every ray are
//      never set up), and reports the segments inside the run with their
//      entry and exit depths and scalars (the surface path of
//      emitSurfacePixel); rank 0 gathers them, composites each pixel's from
//      the opacity in front of the run, and in the segment that reaches the
//      threshold solves for the depth by bisection on the same closed-form
//      integral the segment was coloured with. A fragment that reaches it
//      gives its own depth; a native cell's segment is solved with its
//      extinction taken constant along it; an opaque surface reached
//      before gives the surface's distance.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "render/frame.hpp"
#include "render/native_cell.hpp"

namespace tetvr::render {

namespace {

// A segment inside a pixel's run (wire format: gathered on rank 0).
struct DepthRecord {
  uint32_t pixel;       // y * W + x
  float z0, z1, alpha;  // merge depths and the segment's opacity
  double d0, d1;        // entry and exit depth
  double s0, s1;        // the scalar there
  double ray;           // world length per unit depth; < 0: a native cell's segment (no scalars)
  int32_t piece;        // the TF interval (PreIntegrator::commonInterval) or -1
  uint32_t fragment;    // 1: a surface fragment (d0 == d1)
};
static_assert(sizeof(DepthRecord) == 64, "DepthRecord goes on the wire: 64 bytes");

bool recordBefore(const DepthRecord& a, const DepthRecord& b) {
  if (a.pixel != b.pixel) return a.pixel < b.pixel;
  if (a.z0 != b.z0) return a.z0 < b.z0;
  if (a.z1 != b.z1) return a.z1 < b.z1;  // (a fragment before the segment starting at its depth)
  return a.alpha < b.alpha;
}

// The depth inside record r at which front + (1 - front) alpha(u) reaches thr.
double solveInside(const transfer::PreIntegrator& pre, const DepthRecord& r, double front, double thr) {
  if (r.fragment || !(r.d1 > r.d0)) return r.d0;
  auto reached = [&](double u) {
    double a;
    if (r.ray < 0) {
      a = 1.0 - std::pow(1.0 - double(r.alpha), u);  // constant extinction along the segment
    } else {
      float out[4];
      const double s = r.s0 + (r.s1 - r.s0) * u, L = (r.d1 - r.d0) * r.ray * u;
      if (r.piece >= 0) pre.integrateInAny(r.piece, r.s0, s, L, out);
      else pre.integrateAny(r.s0, s, L, out);
      a = double(out[3]);
    }
    return front + (1.0 - front) * a >= thr;
  };
  double lo = 0, hi = 1;
  for (int i = 0; i < 48; ++i) {
    const double mid = 0.5 * (lo + hi);
    (reached(mid) ? hi : lo) = mid;
  }
  return r.d0 + hi * (r.d1 - r.d0);
}

}  // namespace

void Frame::depthOut(Image& img) {
  const size_t n = size_t(m_W) * size_t(m_H);
  const double thr = m_geom.depthOutOpacity;
  // 1. Every pixel's run (found, entry, exit, front opacity) on every rank.
  std::vector<double> runs(n * 4, 0.0);
  {
    const std::vector<uint32_t> px = ImagePartition::pixelsOf(m_W, m_H, m_P, m_me, m_r.options.interleave);
    for (size_t i = 0; i < px.size(); ++i)
      for (int c = 0; c < 4; ++c) runs[size_t(px[i]) * 4 + size_t(c)] = double(m_window[i * 4 + size_t(c)]);
    if (m_P > 1) m_r.t->allreduce(std::span<double>(runs), ReduceOp::Sum);  // (one owner per pixel)
  }
  // 2. The segments inside the runs: rays stopped at their run's end, every
  // segment through the surface path (PixelGeometry::probe).
  PixelGeometry probe;
  probe.width = m_W, probe.height = m_H, probe.cuts = true, probe.probe = true;
  probe.cut.assign(n, -std::numeric_limits<double>::infinity());
  for (size_t p = 0; p < n; ++p)
    if (runs[p * 4 + 3] != 0) probe.cut[p] = runs[p * 4 + 1];
  probe.fragBegin = m_geom.fragBegin, probe.fragDepth = m_geom.fragDepth, probe.fragZ = m_geom.fragZ;
  probe.computeTiles();
  SpanContext spans = m_spans;
  spans.geom = &probe;
  const FrameContext fc{&m_view, m_r.mesh.nodes.data(), m_r.proj.data(), m_r.behind.data(), &m_pre, m_r.span, &spans};
  const int T = int(m_r.lanes.size());
  std::vector<std::vector<DepthRecord>> found(m_r.lanes.size());
  m_r.pool->run([&](int t) {
    Lane& lane = m_r.lanes[size_t(t)];
    std::vector<DepthRecord>& out = found[size_t(t)];
    ScanCounters sc;
    auto inRun = [&](uint32_t p, float z0, float z1) {
      const double* r = &runs[size_t(p) * 4];
      return r[3] != 0 && z0 >= float(r[0]) && z1 <= float(r[1]);
    };
    struct Sink {
      std::vector<DepthRecord>& out;
      decltype(inRun)& in;
      int W;
      void operator()(uint32_t x, uint32_t y, float zin, float zout, const float* c) {  // native cells
        const uint32_t p = y * uint32_t(W) + x;
        if (in(p, zin, zout)) out.push_back({p, zin, zout, c[3], double(zin), double(zout), 0, 0, -1.0, -1, 0});
      }
      void probe(uint32_t x, uint32_t y, float z0, float z1, const float* c, double d0, double d1, double s0, double s1,
                 double ray, int piece) {
        const uint32_t p = y * uint32_t(W) + x;
        if (in(p, z0, z1)) out.push_back({p, z0, z1, c[3], d0, d1, s0, s1, ray, piece, 0});
      }
    } sink{out, inRun, m_W};
    const float* cellValue = m_r.mesh.cellScalars.empty() ? nullptr : m_r.mesh.cellScalars.data();
    if (!lane.rows.all()) {
      for (size_t chunk = 0; chunk < size_t(T); ++chunk)
        for (uint32_t c : m_r.bins[chunk * size_t(T) + size_t(t)])
          scanConvertMeshCell(fc, m_r.mesh, c, cellValue, lane.rows, sink, sc, lane.scratch);
    } else {
      for (int r : m_visible) {
        const auto& reg = m_r.tree.regions[size_t(r)];
        m_r.checkCancel();
        for (uint32_t c = reg.begin; c < reg.end; ++c)
          scanConvertMeshCell(fc, m_r.mesh, c, cellValue, lane.rows, sink, sc, lane.scratch);
      }
    }
  });
  std::vector<DepthRecord> all;
  for (auto& v : found) all.insert(all.end(), v.begin(), v.end());
  if (m_P > 1) {
    std::vector<std::byte> bytes = m_r.t->gatherBytes(std::as_bytes(std::span<const DepthRecord>(all)), 0, nullptr);
    all.resize(bytes.size() / sizeof(DepthRecord));
    if (!all.empty()) std::memcpy(all.data(), bytes.data(), all.size() * sizeof(DepthRecord));
  }
  if (m_me != 0) return;
  // The fragments inside the runs.
  if (!m_geom.fragBegin.empty())
    for (size_t p = 0; p < n; ++p)
      for (uint32_t k = m_geom.fragBegin[p]; k < m_geom.fragBegin[p + 1]; ++k) {
        const float z = m_geom.fragZ[k];
        const double* r = &runs[p * 4];
        if (r[3] != 0 && z >= float(r[0]) && z <= float(r[1]))
          all.push_back({uint32_t(p), z, z, m_geom.fragRgba[size_t(k) * 4 + 3], m_geom.fragDepth[k], m_geom.fragDepth[k],
                         0, 0, 0, -1, 1});
      }
  std::sort(all.begin(), all.end(), recordBefore);
  img.depth.assign(n, std::numeric_limits<float>::infinity());
  size_t at = 0;
  for (size_t p = 0; p < n; ++p) {
    const int x = int(p % size_t(m_W)), y = int(p / size_t(m_W));
    const double* r = &runs[p * 4];
    const size_t first = at;
    while (at < all.size() && all[at].pixel == p) ++at;
    double depth = std::numeric_limits<double>::infinity();
    if (r[3] != 0) {
      depth = r[1];  // (rounding: the run's end if no segment reaches it)
      double A = r[2];
      for (size_t i = first; i < at; ++i) {
        const double next = A + (1.0 - A) * double(all[i].alpha);
        if (next >= thr) {
          depth = solveInside(m_pre, all[i], A, thr);
          break;
        }
        A = next;
      }
    } else if (m_geom.cuts && std::isfinite(m_geom.cut[p]) && double(img.rgba[p * 4 + 3]) >= thr) {
      depth = m_geom.cut[p];  // the opaque surface behind the volume reaches it
    }
    img.depth[p] = float(depth * m_view.rayLengthPerDepth(x, y));
  }
}

}  // namespace tetvr::render
