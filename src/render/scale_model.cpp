#include "tetvr/scale_model.hpp"

#include "render/image_partition.hpp"

#include <algorithm>
#include <unordered_map>

#include "render/scan_converter.hpp"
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
  for (auto& c : mesh.cells)
    for (uint32_t v : c.v) b.extend(Vec3(mesh.nodes[v].x, mesh.nodes[v].y, mesh.nodes[v].z));
  view::ViewTransform vt(camera, W, H, b);
  std::vector<view::ProjectedNode> proj;
  std::vector<uint8_t> behind;
  vt.project(mesh.nodes, proj, behind);
  transfer::PreIntegrator pre(tf);
  FrameContext fc{&vt, mesh.nodes.data(), proj.data(), behind.data(), &pre};
  ScanCounters k;
  std::vector<RaySegment> scratch;
  uint32_t current = 0;
  auto sink = [&](uint32_t x, uint32_t y, float, float, const float*) {
    m_cell.push_back(current);
    m_pixel.push_back(packPixel(x, y));
  };
  for (size_t i = 0; i < mesh.cells.size(); ++i) {
    current = uint32_t(i);
    render::scanConvertCell(fc, mesh.cells[i], mesh.cellScalars.empty() ? nullptr : &mesh.cellScalars[i], {}, sink, k,
                            scratch);
  }
}

ModelResult ScaleModel::predict(int P, Interleave mode, int depth) const {
  ModelResult r;
  r.ranks = P;
  r.interleave = mode;
  RenderOptions o;
  o.bufferDepth = depth;
  r.depth = o.bufferDepthFor(P);
  r.perRank.assign(size_t(P), ModelRank{});
  for (size_t c = 0; c < m_cells; ++c) ++r.perRank[c % size_t(P)].cells;
  ImagePartition part(m_W, m_H, P, 0, mode);  // owner() does not depend on the rank
  std::unordered_map<uint64_t, uint64_t> pairs;
  pairs.reserve(std::min<size_t>(m_pixel.size(), size_t(P) * 64));
  for (size_t s = 0; s < m_pixel.size(); ++s) {
    const uint32_t src = m_cell[s] % uint32_t(P);
    const uint32_t dst = uint32_t(part.owner(pixelX(m_pixel[s]), pixelY(m_pixel[s])));
    ++r.perRank[src].segments;
    ++r.perRank[dst].mergedIn;
    if (src != dst) {
      ++r.perRank[src].sent;
      ++pairs[uint64_t(src) * uint64_t(P) + dst];
    }
  }
  for (auto& [key, n] : pairs) {
    ModelRank& q = r.perRank[size_t(key / uint64_t(P))];
    q.messages += (n + uint64_t(r.depth) - 1) / uint64_t(r.depth);
  }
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

}  // namespace tetvr
