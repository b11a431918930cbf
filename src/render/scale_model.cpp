#include "tetvr/scale_model.hpp"

#include "render/image_partition.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "render/native_cell.hpp"
#include "transfer/preintegrator.hpp"
#include "view/view_transform.hpp"

namespace tetvr {
using render::FrameContext;
using render::ImagePartition;
using render::ScanCounters;

ScaleModel::ScaleModel(const TetMesh& mesh, const Camera& camera, const TransferFunction& tf, int W, int H)
    : m_W(W), m_H(H), m_cells(mesh.cells.size()) {
  // The renderer's scene bounds: those of the nodes its cells use.
  Bounds b;
  for (size_t c = 0; c < mesh.cells.size(); ++c) {
    uint32_t v[8];
    const int n = mesh.cellNodes(c, v);
    for (int i = 0; i < n; ++i) b.extend(Vec3(mesh.nodes[v[i]].x, mesh.nodes[v[i]].y, mesh.nodes[v[i]].z));
  }
  view::ViewTransform vt(camera, W, H, b);
  std::vector<view::ProjectedNode> proj;
  std::vector<uint8_t> behind;
  vt.project(mesh.nodes, proj, behind);
  transfer::PreIntegrator pre(tf);
  const render::SpanContext spans = render::spanContext(vt, pre);
  FrameContext fc{&vt, mesh.nodes.data(), proj.data(), behind.data(), &pre, render::spanKernel(resolveSimdPath(SimdPath::Auto)), &spans};
  ScanCounters k;
  std::vector<RaySegment> scratch;
  uint32_t current = 0;
  auto sink = [&](uint32_t x, uint32_t y, float, float, const float*) {
    m_cell.push_back(current);
    m_pixel.push_back(packPixel(x, y));
  };
  m_rowLo.assign(mesh.cells.size(), kCulled);
  m_rowHi.assign(mesh.cells.size(), kCulled);
  for (size_t i = 0; i < mesh.cells.size(); ++i) {
    current = uint32_t(i);
    const render::Footprint fp = render::meshFootprint(fc, mesh, uint32_t(i));
    if (fp.kind == render::Footprint::Clipped) m_rowLo[i] = m_rowHi[i] = kClipped;
    if (fp.kind == render::Footprint::Box) m_rowLo[i] = int32_t(fp.y0), m_rowHi[i] = int32_t(fp.y1);
    render::scanConvertMeshCell(fc, mesh, uint32_t(i), mesh.cellScalars.empty() ? nullptr : mesh.cellScalars.data(), {},
                                sink, k, scratch);
  }
  m_nativeCells = k.nativeCells, m_nativeSegments = k.nativeSegments;
}

ModelResult ScaleModel::predict(int P, Interleave mode, int depth, int threads, int bandRows) const {
  ModelResult r;
  r.ranks = P;
  r.interleave = mode;
  RenderOptions o;
  o.bufferDepth = depth;
  o.height = m_H;
  o.bandRows = bandRows;
  r.depth = o.bufferDepthFor(P);
  const int T = std::max(1, threads);
  r.threads = T;
  r.bandRows = T > 1 ? o.bandRowsFor(T) : 0;
  const int h = T > 1 ? r.bandRows : m_H + 1;
  auto laneOf = [&](int y) { return (y / h) % T; };
  r.perThread.assign(size_t(P) * size_t(T), ModelThread{});
  // Set-ups: each thread whose bands the cell's rows touch (every thread for a clipped cell).
  uint64_t distinct = 0;
  for (size_t c = 0; c < m_cells; ++c) {
    if (m_rowLo[c] == kCulled) continue;
    ModelThread* lanes = &r.perThread[(c % size_t(P)) * size_t(T)];
    ++distinct;
    if (m_rowLo[c] == kClipped || m_rowHi[c] / h - m_rowLo[c] / h + 1 >= T) {  // bands of every thread
      for (int t = 0; t < T; ++t) ++lanes[t].setups;
      continue;
    }
    for (int band = m_rowLo[c] / h; band <= m_rowHi[c] / h; ++band) ++lanes[band % T].setups;
  }
  for (auto& q : r.perThread) r.setups += q.setups;
  r.duplicatedSetups = r.setups - distinct;
  r.perRank.assign(size_t(P), ModelRank{});
  for (size_t c = 0; c < m_cells; ++c) ++r.perRank[c % size_t(P)].cells;
  ImagePartition part(m_W, m_H, P, 0, mode);  // owner() does not depend on the rank
  std::unordered_map<uint64_t, uint64_t> pairs;
  pairs.reserve(std::min<size_t>(m_pixel.size(), size_t(P) * 64));
  for (size_t s = 0; s < m_pixel.size(); ++s) {
    const uint32_t src = m_cell[s] % uint32_t(P);
    const uint32_t dst = uint32_t(part.owner(pixelX(m_pixel[s]), pixelY(m_pixel[s])));
    const uint32_t lane = uint32_t(laneOf(int(pixelY(m_pixel[s]))));
    ++r.perRank[src].segments;
    ++r.perRank[dst].mergedIn;
    ++r.perThread[size_t(src) * size_t(T) + lane].segments;
    if (src != dst) {
      ++r.perRank[src].sent;
      ++pairs[(uint64_t(src) * uint64_t(T) + lane) * uint64_t(P) + dst];  // each thread has its own stream
    }
  }
  for (auto& [key, n] : pairs) {
    ModelRank& q = r.perRank[size_t(key / uint64_t(P) / uint64_t(T))];
    q.messages += (n + uint64_t(r.depth) - 1) / uint64_t(r.depth);
  }
  double segMax = 0, segSum = 0;
  for (auto& q : r.perThread) segMax = std::max(segMax, double(q.segments)), segSum += double(q.segments);
  r.threadImbalance = segSum > 0 ? segMax / (segSum / double(r.perThread.size())) : 1;
  double sumSeg = 0, maxSeg = 0, sumIn = 0, maxIn = 0, sumMsg = 0;
  for (auto& q : r.perRank) {
    q.bytesSent = q.sent * sizeof(RaySegment);
    sumSeg += double(q.segments), maxSeg = std::max(maxSeg, double(q.segments));
    sumIn += double(q.mergedIn), maxIn = std::max(maxIn, double(q.mergedIn));
    r.meanBytesSent += double(q.bytesSent) / P;
    r.maxBytesSent = std::max(r.maxBytesSent, double(q.bytesSent));
    sumMsg += double(q.messages);
  }
  r.scanImbalance = sumSeg > 0 ? maxSeg / (sumSeg / P) : 1;
  r.mergeImbalance = sumIn > 0 ? maxIn / (sumIn / P) : 1;
  r.meanMessages = sumMsg / P;
  return r;
}

void ScaleModel::countNodes(const TetMesh& mesh, ModelResult& r) {
  const size_t P = r.perRank.size();
  // One pass per rank over its cells, a stamp per node: a node counts once per rank.
  std::vector<uint32_t> stamp(mesh.nodes.size(), UINT32_MAX);
  for (size_t q = 0; q < P; ++q) {
    uint64_t n = 0;
    for (size_t c = q; c < mesh.cells.size(); c += P) {
      uint32_t v[8];
      const int k = mesh.cellNodes(c, v);
      for (int i = 0; i < k; ++i)
        if (stamp[v[i]] != uint32_t(q)) stamp[v[i]] = uint32_t(q), ++n;
    }
    r.perRank[q].nodes = n;
  }
}

void ScaleModel::predictMemory(ModelResult& r, const MemoryModel& memory, double refine) const {
  const double k = std::max(1.0, refine), k3 = std::cbrt(k);
  RenderOptions o;
  o.width = m_W, o.height = m_H;
  const int P = r.ranks;
  if (k > 1) r.meanBytesSent *= k3, r.maxBytesSent *= k3, r.meanMessages *= k3;
  for (size_t q = 0; q < r.perRank.size(); ++q) {
    ModelRank& m = r.perRank[q];
    if (k > 1) {
      // The refined mesh: k times the cells and nodes, k^(1/3) times the segments.
      auto scale = [](uint64_t v, double f) { return uint64_t(std::llround(double(v) * f)); };
      m.cells = scale(m.cells, k), m.nodes = scale(m.nodes, k);
      m.segments = scale(m.segments, k3), m.mergedIn = scale(m.mergedIn, k3), m.sent = scale(m.sent, k3);
      m.bytesSent = m.sent * sizeof(RaySegment);
      m.messages = scale(m.messages, k3);
    }
    const auto st = memory.stages(double(m.cells), double(m.nodes),
                                  double(estimateImageBytes(o, P, r.threads, q == 0)));
    m.peakStage = int(std::max_element(st.begin(), st.end()) - st.begin());
    m.peakBytes = uint64_t(st[size_t(m.peakStage)]);
  }
}

}  // namespace tetvr
