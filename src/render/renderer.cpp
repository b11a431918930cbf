// The frame loop of one process: project the nodes, visit the k-d regions in
// front-to-back order, scan-convert each cell and merge its segments into the
// per-pixel run lists, then composite every pixel.
#include "tetvr/renderer.hpp"

#include <chrono>
#include <fstream>

#include "partition/kd_tree.hpp"
#include "render/scan_converter.hpp"
#include "render/segment_store.hpp"

namespace tetvr {

using Clock = std::chrono::steady_clock;
static double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Renderer::Impl {
  TetMesh mesh;
  RenderOptions options;
  SerialCollective serial;
  Collective* comm;
  partition::KdTree tree;
  Bounds bounds;
  std::vector<view::ProjectedNode> proj;
  std::vector<uint8_t> behind;
};

Renderer::Renderer(TetMesh mesh, const RenderOptions& options, Collective* comm) : m_impl(new Impl) {
  Impl& m = *m_impl;
  m.mesh = std::move(mesh);
  m.options = options;
  m.comm = comm ? comm : &m.serial;
  if (options.width < 1 || options.height < 1 || options.width > 32768 || options.height > 32768)
    throw InputError("image size must be between 1x1 and 32768x32768");
  m.tree = partition::buildKdTree(m.mesh, options.regions, *m.comm);
  for (auto& r : m.tree.regions) m.bounds.extend(r.cellBounds);
}

Renderer::~Renderer() = default;
const TetMesh& Renderer::mesh() const { return m_impl->mesh; }
Bounds Renderer::bounds() const { return m_impl->bounds; }
uint64_t Renderer::treeHash() const { return m_impl->tree.hash(); }

Image Renderer::render(const Camera& camera, const TransferFunction& tf, FrameStats* stats) {
  Impl& m = *m_impl;
  auto t0 = Clock::now();
  FrameStats st;
  const int W = m.options.width, H = m.options.height;
  view::ViewTransform vt(camera, W, H, m.bounds);
  vt.project(m.mesh.nodes, m.proj, m.behind);
  transfer::PreIntegrator pre(tf);
  st.projectSeconds = since(t0);

  auto t1 = Clock::now();
  render::FrameContext fc{&vt, m.mesh.nodes.data(), m.proj.data(), m.behind.data(), &pre};
  render::SegmentStore store(size_t(W) * size_t(H), float(m.options.earlyTermination));
  auto sink = [&](uint32_t pixel, float zin, float zout, const float* c) {
    store.insert(pixel, zin, zout, c[0], c[1], c[2], c[3]);
  };
  render::ScanCounters sc;
  std::vector<RaySegment> scratch;
  for (int r : m.tree.viewOrder(vt.eye(), vt.forward(), vt.parallel())) {
    const auto& reg = m.tree.regions[size_t(r)];
    if (!vt.mayBeVisible(reg.cellBounds)) {
      ++st.culledRegions;
      continue;
    }
    for (uint32_t c = reg.begin; c < reg.end; ++c) render::scanConvertCell(fc, m.mesh.cells[c], sink, sc, scratch);
  }
  st.scanSeconds = since(t1);

  auto t2 = Clock::now();
  Image img(W, H);
  for (uint32_t p = 0; p < uint32_t(W) * uint32_t(H); ++p) store.composite(p, &img.rgba[size_t(p) * 4]);
  st.compositeSeconds = since(t2);

  st.cells = sc.cells;
  st.culledCells = sc.culled;
  st.clippedCells = sc.clipped;
  st.segments = sc.segments;
  st.merges = store.counters().merges;
  st.dropped = store.counters().dropped;
  st.composited = store.composited();
  st.peakRuns = store.counters().peakRuns;
  st.seconds = since(t0);
  if (stats) *stats = st;
  return img;
}

size_t peakResidentBytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return size_t(std::stoull(line.substr(6))) * 1024;
  return 0;
}

}  // namespace tetvr
