// The frame loop: project this rank's nodes, visit the k-d regions in the same
// front-to-back order on every rank, scan-convert each cell and route its
// segments (own pixels are merged directly, others go into the exchange),
// poll for arrived buffers every few cells, finish the exchange, composite
// the owned pixels and gather them on rank 0.
#include "tetvr/renderer.hpp"

#include <fstream>

#include "comm/segment_exchange.hpp"
#include "partition/decomposition.hpp"
#include "partition/kd_tree.hpp"
#include "render/image_partition.hpp"
#include "render/ordered_merge.hpp"
#include "render/scan_converter.hpp"
#include "render/segment_store.hpp"
#include "stats/timeline.hpp"

namespace tetvr {

void RenderOptions::validate() const {
  if (width < 1 || height < 1 || width > 32768 || height > 32768)
    throw InputError("image size " + std::to_string(width) + "x" + std::to_string(height) +
                     ": each side must lie in [1, 32768]");
  if (regions < 1) throw InputError("regions must be at least 1");
  if (bufferDepth < 0) throw InputError("buffer depth must be at least 1 (0: automatic)");
  if (size_t(bufferDepth) * sizeof(RaySegment) > size_t(1) << 30) throw InputError("buffer depth is too large");
  if (buffers < 1) throw InputError("buffers must be at least 1");
  if (pollInterval < 1) throw InputError("poll interval must be at least 1");
  if (syncInterval < 0) throw InputError("sync interval must not be negative");
  if (!(earlyTermination > 0 && earlyTermination <= 1)) throw InputError("early termination must lie in (0, 1]");
}

int RenderOptions::bufferDepthFor(int ranks) const {
  return bufferDepth > 0 ? bufferDepth : std::clamp(4000 / std::max(1, ranks), 64, 4000);
}

struct Renderer::Impl {
  TetMesh mesh;
  RenderOptions options;
  SerialTransport serial;
  Transport* t = nullptr;   // never null (serial for one process)
  bool parallel = false;    // more than one rank
  partition::KdTree tree;
  partition::ScalarRoute route;
  SetupStats setup;
  Bounds bounds;
  std::vector<view::ProjectedNode> proj;
  std::vector<uint8_t> behind;
  std::unique_ptr<comm::SegmentExchange> exchange;
  // The frame's segment store and merge queues, kept from frame to frame so
  // that their memory is reused (allocated afresh, they cost a rank 1-2 ms of
  // page faults per frame).
  std::unique_ptr<render::SegmentStore> store;
  std::unique_ptr<render::OrderedMerge> queues;
  std::vector<float> local;  // the composited owned pixels
  // Set for the duration of a frame, for the exchange's delivery callback.
  render::OrderedMerge* merge = nullptr;
  const render::ImagePartition* part = nullptr;
  uint32_t frontier = 0;  // this rank's scan conversion has passed every place below
  size_t keep = 0;        // own or arrived segments that may wait

  void build(const MeshPart& p, const RenderOptions& o, Transport* transport);
};

void Renderer::Impl::build(const MeshPart& p, const RenderOptions& o, Transport* transport) {
  options = o;
  t = transport ? transport : &serial;
  parallel = t->size() > 1;
  options.validate();
  const double t0 = t->wtime();
  partition::Assembled a = partition::assemble(p, options.distribution, *t);
  mesh = std::move(a.mesh);
  route = std::move(a.route);
  setup.inputCells = p.tets.count;
  setup.zeroVolume = a.report.zeroVolume;
  setup.inverted = a.report.inverted;
  setup.cells = mesh.cells.size();
  setup.nodes = mesh.nodes.size();
  setup.bytesReceived = a.report.bytesReceived;
  double total = double(mesh.cells.size());
  t->allreduceSum({&total, 1});
  setup.totalCells = uint64_t(total);
  if (setup.totalCells == 0) throw InputError("the mesh has no cells with non-zero volume: nothing to render");
  tree = partition::buildKdTree(mesh, options.regions, *t, a.cellIds);
  for (auto& r : tree.regions) bounds.extend(r.cellBounds);
  if (parallel) {
    comm::ExchangeOptions eo;
    eo.depth = options.bufferDepthFor(t->size());
    eo.buffers = options.buffers;
    exchange = std::make_unique<comm::SegmentExchange>(*t, eo, [this](const RaySegment* s, size_t n) {
      for (size_t i = 0; i < n; ++i) merge->arrived(part->local(pixelX(s[i].pixel), pixelY(s[i].pixel)), s[i]);
    }, [this] { merge->release(frontier, keep); });
  }
  setup.seconds = t->wtime() - t0;
}

Renderer::Renderer(const MeshPart& part, const RenderOptions& options, Transport* transport) : m_impl(new Impl) {
  m_impl->build(part, options, transport);
}
Renderer::Renderer(const TetMesh& mesh, const RenderOptions& options, Transport* transport) : m_impl(new Impl) {
  m_impl->build(viewAsPart(mesh), options, transport);
}

Renderer::~Renderer() = default;
const RenderOptions& Renderer::options() const { return m_impl->options; }
const SetupStats& Renderer::setupStats() const { return m_impl->setup; }
const TetMesh& Renderer::localMesh() const { return m_impl->mesh; }
Bounds Renderer::bounds() const { return m_impl->bounds; }
double Renderer::scalarMin() const { return m_impl->mesh.scalarMin; }
double Renderer::scalarMax() const { return m_impl->mesh.scalarMax; }
const std::string& Renderer::field() const { return m_impl->mesh.field; }
bool Renderer::cellData() const { return !m_impl->mesh.cellScalars.empty(); }
uint64_t Renderer::treeHash() const { return m_impl->tree.hash(); }

void Renderer::setScalars(const MeshPart& values) {
  Impl& m = *m_impl;
  partition::routeScalars(m.route, values, m.tree.cellOrder, m.mesh, *m.t);
}

void Renderer::setImageSize(int width, int height) {
  Impl& m = *m_impl;
  RenderOptions o = m.options;
  o.width = width, o.height = height;
  o.validate();
  if (width == m.options.width && height == m.options.height) return;
  m.options = o;
  m.store.reset();  // sized for the owned pixels: made anew at the next frame
  m.queues.reset();
}

Image Renderer::render(const Camera& camera, const TransferFunction& tf, FrameStats* stats) {
  using stats::Component;
  Impl& m = *m_impl;
  FrameStats st;
  stats::Timeline tl;
  tl.start(Component::Init);
  const int W = m.options.width, H = m.options.height;
  const int P = m.t->size(), me = m.t->rank();
  view::ViewTransform vt(camera, W, H, m.bounds);
  vt.project(m.mesh.nodes, m.proj, m.behind);
  transfer::PreIntegrator pre(tf);
  render::ImagePartition part(W, H, P, me, m.options.interleave);
  if (!m.store) m.store = std::make_unique<render::SegmentStore>(part.ownedCount(), float(m.options.earlyTermination));
  m.store->reset();
  render::SegmentStore& store = *m.store;
  comm::SegmentExchange* ex = m.exchange.get();
  // Poll every --poll-interval cells, or sooner once the block made half a
  // send buffer of own segments: large cells (high resolutions) make many
  // segments each, and the exchange must progress at the rate buffers fill,
  // not cells pass.
  const size_t batchLimit = ex ? size_t(std::max(64, ex->depth() / 2)) : 4096;
  // Own segments wait (in visiting order) for the other ranks' segments of
  // the same cells, up to a few send buffers' worth (see ordered_merge.hpp);
  // one process merges each segment as it is made (no queue: measured 4-7%
  // faster per frame than merging each block's segments after the block).
  if (!m.queues)
    m.queues = std::make_unique<render::OrderedMerge>(store, ex ? std::clamp<size_t>(16 * size_t(ex->depth()), 8192, 65536) : 0);
  render::OrderedMerge& merge = *m.queues;
  merge.reset();
  // Room for two blocks' segments before the oldest must go in anyway.
  m.keep = ex ? merge.capacity() - std::min(2 * batchLimit, merge.capacity() / 2) : 0;
  m.frontier = 0;
  m.merge = &merge;
  m.part = &part;
  if (ex) ex->beginFrame(&tl);

  // Cells are scan-converted in blocks of --poll-interval. A segment for
  // another rank's pixel goes straight into that rank's send buffer (the
  // owner is a per-row look-up); this rank's own segments are queued by local
  // pixel index and merged as the other ranks' segments of the same cells
  // arrive, or at once in one process (so there its merge time counts as
  // scan conversion: docs/stats.md).
  render::FrameContext fc{&vt, m.mesh.nodes.data(), m.proj.data(), m.behind.data(), &pre};
  render::ScanCounters sc;
  std::vector<RaySegment> scratch;
  uint32_t cellOrder = 0;  // the current cell's place in the global visiting order
  auto sink = [&](uint32_t x, uint32_t y, float zin, float zout, const float* c) {
    if (!ex) {  // one process: the serial order is the order of the scan
      store.insert(part.local(x, y), zin, zout, c[0], c[1], c[2], c[3]);
      return;
    }
    const int dest = part.owner(x, y);
    if (dest != me)
      ex->push(dest, {packPixel(x, y), zin, zout, c[0], c[1], c[2], c[3], cellOrder});
    else
      merge.own({part.local(x, y), zin, zout, c[0], c[1], c[2], c[3], cellOrder});
  };
  uint64_t peakHeld = 0;  // runs in the store plus own segments waiting
  // (Only switching components when there is work for them keeps the timer
  // cost low for the many cells that cover no pixel.)
  auto flushBatch = [&] {
    if (ex) ex->poll();
    peakHeld = std::max<uint64_t>(peakHeld, store.counters().runs + merge.waiting());
    if (merge.waiting()) {
      tl.to(Component::Merge);
      if (ex) {
        m.frontier = cellOrder;  // every own segment before this cell is queued
        merge.release(m.frontier, m.keep);
      } else {
        merge.releaseAll();
      }
    }
    merge.resetAdded();
  };
  tl.to(Component::Misc);
  const auto order = m.tree.viewOrder(vt.eye(), vt.forward(), vt.parallel());
  const float* cellValue = m.mesh.cellScalars.empty() ? nullptr : m.mesh.cellScalars.data();
  const uint32_t block = uint32_t(m.options.pollInterval);
  uint64_t regionBase = 0;  // the place widths of the regions visited before
  for (int r : order) {
    const auto& reg = m.tree.regions[size_t(r)];
    const uint64_t base = regionBase;
    regionBase += reg.placeWidth;
    if (!vt.mayBeVisible(reg.cellBounds)) {
      ++st.culledRegions;
      continue;
    }
    // Checkpoints at S evenly spaced points of the region's cells, S from
    // the region's global size, so every rank calls the same number.
    const int S = ex && m.options.syncInterval > 0
                      ? int(std::max<double>(1, std::round(reg.globalCells / (double(P) * m.options.syncInterval))))
                      : 0;
    const uint64_t count = reg.end - reg.begin, parts = uint64_t(std::max(S, 1));
    for (uint64_t j = 1; j <= parts; ++j) {
      uint32_t c = reg.begin + uint32_t(count * (j - 1) / parts);
      const uint32_t stop = reg.begin + uint32_t(count * j / parts);
      while (c < stop) {
        tl.to(Component::Scvt);
        const uint32_t e = std::min(stop, c + block);
        while (c < e) {
          if (ex) cellOrder = uint32_t(base + m.tree.cellPlace[c]);
          render::scanConvertCell(fc, m.mesh.cells[c], cellValue ? cellValue + c : nullptr, sink, sc, scratch);
          ++c;
          if (merge.added() >= batchLimit) break;
        }
        flushBatch();
      }
      if (S) ex->checkpoint();
    }
    tl.to(Component::Misc);
  }
  if (ex) {
    tl.to(Component::Copy);
    m.frontier = UINT32_MAX;  // no own segments come any more
    ex->finish();  // flush, then merge until the exchange is complete
    const auto& k = ex->counters();
    st.segmentsSent = k.segmentsSent;
    st.segmentsReceived = k.segmentsReceived;
    st.messagesSent = k.messagesSent;
    st.bytesSent = k.bytesSent;
    st.blockedSends = k.blockedSends;
  }

  tl.to(Component::Merge);  // what still waits, then the final front-to-back composite
  merge.releaseAll();
  std::vector<float>& local = m.local;
  local.resize(part.ownedCount() * 4);
  for (uint32_t p = 0; p < uint32_t(part.ownedCount()); ++p) store.composite(p, &local[size_t(p) * 4]);
  st.cells = sc.cells;
  st.culledCells = sc.culled;
  st.clippedCells = sc.clipped;
  st.segments = sc.segments;
  st.merges = store.counters().merges;
  st.dropped = store.counters().dropped;
  st.composited = store.composited();
  st.peakRuns = std::max<uint64_t>(store.counters().peakRuns, peakHeld);
  st.received = store.counters().received;
  m.merge = nullptr;
  m.part = nullptr;

  Image img;
  tl.to(Component::SyncWait);  // gathering the image and the end-of-frame checks
  if (!m.parallel) {
    img = Image(W, H);
    img.rgba = std::move(local);
    st.totalSegments = st.segments, st.maxPeakRuns = st.peakRuns;
  } else {
    std::vector<float> all = m.t->gatherFloats(local, 0);
    if (me == 0) {
      img = Image(W, H);
      size_t off = 0;
      for (int r = 0; r < P; ++r) {
        auto px = render::ImagePartition::pixelsOf(W, H, P, r, m.options.interleave);
        for (size_t i = 0; i < px.size(); ++i)
          for (int c = 0; c < 4; ++c) img.rgba[size_t(px[i]) * 4 + size_t(c)] = all[off + i * 4 + size_t(c)];
        off += px.size() * 4;
      }
    }
    // Nothing is lost: every segment sent was received, every one generated merged.
    uint64_t sums[4] = {st.segments, st.segmentsSent, st.segmentsReceived, st.received};
    m.t->allreduce(std::span<uint64_t>(sums), ReduceOp::Sum);
    uint64_t peak = st.peakRuns;
    m.t->allreduce(std::span<uint64_t>(&peak, 1), ReduceOp::Max);
    st.totalSegments = sums[0], st.totalSent = sums[1], st.totalReceived = sums[2];
    st.maxPeakRuns = peak;
    if (sums[1] != sums[2] || sums[0] != sums[3])
      throw std::runtime_error("segment exchange lost segments: " + std::to_string(sums[1]) + " sent, " +
                               std::to_string(sums[2]) + " received; " + std::to_string(sums[0]) + " generated, " +
                               std::to_string(sums[3]) + " merged");
  }
  stats::toFrameTimes(tl.finish(), st.times);
  st.seconds = tl.wallSeconds();
  st.peakMemoryBytes = peakResidentBytes();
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
