#include "render/frame.hpp"

#include "render/native_cell.hpp"

#include <stdexcept>

namespace tetvr::render {

using stats::Component;

Frame::Frame(RendererState& r, const Camera& camera, const TransferFunction& tf, const FrameGeometry& geometry)
    : m_r(r),
      m_W(r.options.width),
      m_H(r.options.height),
      m_P(r.t->size()),
      m_me(r.t->rank()),
      m_view(camera, m_W, m_H, r.bounds),
      m_pre(tf),
      m_input(geometry),
      m_spans(spanContext(m_view, m_pre)),
      m_part(m_W, m_H, m_P, m_me, r.options.interleave) {}

Image Frame::run(FrameStats& st) {
  // One clock for the frame, the threads' timelines and the stages (the
  // time-stamp counter of stats/timeline.hpp).
  const uint64_t start = stats::ticks();
  auto since = [](uint64_t t0) { return double(stats::ticks() - t0) * stats::secondsPerTick(); };
  const int T = int(m_r.lanes.size());
  m_work.assign(size_t(T), Work{});
  stats::Timeline head;
  head.start(Component::Init);
  // The surfaces of every rank, the same on each (collective).
  m_geom = preparePixelGeometry(m_input, m_view, *m_r.t);
  m_spans.geom = m_geom.active() ? &m_geom : nullptr;
  m_r.proj.resize(m_r.mesh.nodes.size());
  m_r.behind.resize(m_r.mesh.nodes.size());
  m_r.pool->run([this](int t) { project(t); });
  head.to(Component::Misc);
  m_order = m_r.tree.viewOrder(m_view.eye(), m_view.forward(), m_view.parallel());
  for (int r : m_order) {
    if (m_view.mayBeVisible(m_r.tree.regions[size_t(r)].cellBounds)) m_visible.push_back(r);
    else ++m_culledRegions;
  }
  m_r.local.resize(m_part.ownedCount() * 4);
  if (m_geom.depthOutOpacity > 0) m_window.assign(m_part.ownedCount() * 4, 0.0f);
  if (T > 1) {
    m_r.bins.resize(size_t(T) * size_t(T));
    for (Lane& lane : m_r.lanes) prepareLane(lane);  // the bands
    m_r.pool->run([this](int t) { bin(t); });
  }
  const auto headTimes = head.finish();

  const uint64_t lanesStart = stats::ticks();
  m_r.pool->run([this](int t) {
    Lane& lane = m_r.lanes[size_t(t)];
    Work& w = m_work[size_t(t)];
    w.tl.start(Component::Init);
    prepareLane(lane);
    scan(lane, w);
    finish(lane, w);
    composite(lane, w);
    w.times = w.tl.finish();
  });
  m_lanesWall = since(lanesStart);

  stats::Timeline tail;
  tail.start(Component::SyncWait);  // gathering the image and the end-of-frame checks
  collect(st);
  Image img = gather(st);
  if (m_geom.depthOutOpacity > 0) depthOut(img);
  const auto tailTimes = tail.finish();

  // The rank's components: the threads' mean, what the calling thread did
  // before and after them, and (sync_wait) the time the threads waited for
  // the last of them to finish.
  std::array<double, stats::kComponents> sum{};
  double meanSpan = 0;
  for (const Work& w : m_work) {
    for (int c = 0; c < stats::kComponents; ++c) sum[size_t(c)] += w.times[size_t(c)] / T;
    meanSpan += w.tl.wallSeconds() / T;
  }
  for (int c = 0; c < stats::kComponents; ++c) sum[size_t(c)] += headTimes[size_t(c)] + tailTimes[size_t(c)];
  sum[size_t(Component::SyncWait)] += std::max(0.0, m_lanesWall - meanSpan);
  st.seconds = since(start);
  // What lies between the stages (handing the work to the threads, a
  // descheduled moment there) is synchronisation too: the components tile
  // the frame.
  double accounted = 0;
  for (double v : sum) accounted += v;
  sum[size_t(Component::SyncWait)] += std::max(0.0, st.seconds - accounted);
  stats::toFrameTimes(sum, st.times);
  st.peakMemoryBytes = peakResidentBytes();
  return img;
}

void Frame::project(int thread) {
  const size_t n = m_r.mesh.nodes.size(), T = m_r.lanes.size();
  const size_t begin = n * size_t(thread) / T, end = n * size_t(thread + 1) / T;
  m_view.project(m_r.mesh.nodes.data(), begin, end, m_r.proj.data(), m_r.behind.data());
}

void Frame::bin(int thread) {
  const size_t T = m_r.lanes.size();
  const partition::KdTree& tree = m_r.tree;
  // This thread's chunk: visible cells [from, to) of the visiting order.
  uint64_t total = 0;
  for (int r : m_visible) total += tree.regions[size_t(r)].end - tree.regions[size_t(r)].begin;
  const uint64_t from = total * uint64_t(thread) / T, to = total * uint64_t(thread + 1) / T;
  std::vector<uint32_t>* out = &m_r.bins[size_t(thread) * T];
  for (size_t u = 0; u < T; ++u) out[u].clear();
  Work& w = m_work[size_t(thread)];
  const FrameContext fc{&m_view, m_r.mesh.nodes.data(), m_r.proj.data(), m_r.behind.data(), &m_pre, m_r.span, &m_spans};
  const RowBands& rows = m_r.lanes[0].rows;  // every thread's bands have this height and count
  const int h = rows.height;
  uint64_t at = 0;  // visible cells before the current region
  for (int r : m_visible) {
    const auto& reg = tree.regions[size_t(r)];
    const uint64_t n = reg.end - reg.begin;
    if (at + n <= from || at >= to) {
      at += n;
      continue;
    }
    const uint32_t c0 = reg.begin + uint32_t(std::max(from, at) - at), c1 = reg.begin + uint32_t(std::min(to, at + n) - at);
    at += n;
    w.binned += c1 - c0;
    for (uint32_t c = c0; c < c1; ++c) {
      w.binNative += !m_r.mesh.isTet(c);
      const Footprint fp = meshFootprint(fc, m_r.mesh, c);
      if (fp.kind == Footprint::Culled) {
        ++w.binCulled;
        continue;
      }
      if (fp.kind == Footprint::Box && m_spans.geom) {
        uint32_t slot[8];
        const int nv = m_r.mesh.cellNodes(c, slot);
        if (behindSurfaces(fc, slot, nv, int(fp.x0), int(fp.x1), int(fp.y0), int(fp.y1))) {
          ++w.binBehind;
          continue;
        }
      }
      if (fp.kind == Footprint::Clipped) {  // every thread keeps its rows of it
        ++w.binClipped;
        for (size_t u = 0; u < T; ++u) out[u].push_back(c);
        continue;
      }
      const int b0 = int(fp.y0) / h, b1 = int(fp.y1) / h;
      if (b1 - b0 + 1 >= int(T)) {  // bands of every thread
        for (size_t u = 0; u < T; ++u) out[u].push_back(c);
        continue;
      }
      for (int band = b0; band <= b1; ++band) out[size_t(band) % T].push_back(c);
    }
  }
}

void Frame::prepareLane(Lane& lane) {
  if (lane.store) return;
  const int T = int(m_r.lanes.size());
  const size_t t = size_t(&lane - m_r.lanes.data());
  if (T > 1) lane.rows = RowBands{m_r.options.bandRowsFor(T), T, int(t)};
  lane.part = std::make_unique<ImagePartition>(m_W, m_H, m_P, m_me, m_r.options.interleave, lane.rows);
  lane.store = std::make_unique<SegmentStore>(lane.part->ownedCount(), float(m_r.options.earlyTermination));
  if (lane.exchange)
    lane.merge = std::make_unique<OrderedMerge>(*lane.store, m_P, m_me,
                                                std::clamp<size_t>(16 * size_t(lane.exchange->depth()), 8192, 65536));
}

void Frame::scan(Lane& lane, Work& w) {
  stats::Timeline& tl = w.tl;
  SegmentStore& store = *lane.store;
  store.reset();
  insertFragments(lane, w);
  OrderedMerge* merge = lane.merge.get();
  if (merge) merge->reset();
  comm::SegmentExchange* ex = lane.exchange.get();
  if (ex) ex->beginFrame(&tl);
  const ImagePartition& part = *lane.part;
  const partition::KdTree& tree = m_r.tree;
  const TetMesh& mesh = m_r.mesh;
  const float* cellValue = m_r.mesh.cellScalars.empty() ? nullptr : m_r.mesh.cellScalars.data();
  const FrameContext fc{&m_view, m_r.mesh.nodes.data(), m_r.proj.data(), m_r.behind.data(), &m_pre, m_r.span, &m_spans};
  ScanCounters& sc = w.counters;
  tl.to(Component::Misc);

  if (!ex) {
    // One rank: the serial order is the order of the scan; every segment is
    // merged as it is made (no queue; docs/performance.md).
    auto sink = [&](uint32_t x, uint32_t y, float zin, float zout, const float* c) {
      store.insert(part.local(x, y), zin, zout, c[0], c[1], c[2], c[3]);
    };
    if (!lane.rows.all()) {  // the cells binned for this thread, chunk by chunk
      tl.to(Component::Scvt);
      const size_t T = m_r.lanes.size(), t = size_t(&lane - m_r.lanes.data());
      for (size_t chunk = 0; chunk < T; ++chunk) {
        const std::vector<uint32_t>& list = m_r.bins[chunk * T + t];
        for (size_t i = 0; i < list.size(); ++i) {
          if (i % 4096 == 0) m_r.checkCancel();
          const uint32_t c = list[i];
          scanConvertMeshCell(fc, mesh, c, cellValue, lane.rows, sink, sc, lane.scratch);
        }
      }
      tl.to(Component::Misc);
      return;
    }
    for (int r : m_visible) {
      const auto& reg = tree.regions[size_t(r)];
      m_r.checkCancel();
      tl.to(Component::Scvt);
      for (uint32_t c = reg.begin; c < reg.end; ++c)
        scanConvertMeshCell(fc, mesh, c, cellValue, lane.rows, sink, sc, lane.scratch);
      tl.to(Component::Misc);
    }
    return;
  }

  // Several ranks. A segment for another rank's pixel goes straight into that
  // rank's send buffer (the owner is a per-row look-up); this rank's own wait
  // in the ordered merge for the other ranks' segments of earlier cells.
  // Poll every --poll-interval cells, or sooner once the block made half a
  // send buffer of own segments: large cells (high resolutions) make many
  // segments each, and the exchange must progress at the rate buffers fill,
  // not cells pass.
  const size_t batchLimit = size_t(std::max(64, ex->depth() / 2));
  uint32_t cellOrder = 0;  // the current cell's place in the global visiting order
  auto sink = [&](uint32_t x, uint32_t y, float zin, float zout, const float* c) {
    const int dest = part.owner(x, y);
    if (dest != m_me)
      ex->push(dest, {packPixel(x, y), zin, zout, c[0], c[1], c[2], c[3], cellOrder});
    else
      merge->own({part.local(x, y), zin, zout, c[0], c[1], c[2], c[3], cellOrder});
  };
  // (Only switching components when there is work for them keeps the timer
  // cost low for the many cells that cover no pixel.)
  auto flushBatch = [&] {
    m_r.checkCancel();
    ex->poll();
    w.peakHeld = std::max<uint64_t>(w.peakHeld, store.counters().runs + merge->waiting());
    merge->advance(m_me, cellOrder);  // every own segment up to this cell is queued
    if (merge->waiting()) {
      tl.to(Component::Merge);
      merge->release();
    }
    merge->resetAdded();
  };
  const uint32_t block = uint32_t(m_r.options.pollInterval);
  // Several threads: this thread's binned cells, in visiting order, consumed
  // as the walk over the regions and their checkpoint parts passes them.
  const size_t T = m_r.lanes.size(), self = size_t(&lane - m_r.lanes.data());
  size_t chunk = 0, at = 0;
  auto nextBinned = [&]() -> uint32_t {
    while (chunk < T && at == m_r.bins[chunk * T + self].size()) ++chunk, at = 0;
    return chunk < T ? m_r.bins[chunk * T + self][at] : UINT32_MAX;
  };
  uint64_t regionBase = 0;  // the place widths of the regions visited before
  size_t visible = 0;       // the next entry of m_visible
  for (int r : m_order) {
    const auto& reg = tree.regions[size_t(r)];
    const uint64_t base = regionBase;
    regionBase += reg.placeWidth;
    if (visible == m_visible.size() || m_visible[visible] != r) continue;  // culled
    ++visible;
    // Checkpoints at S evenly spaced points of the region's cells, S from
    // the region's global size, so every rank (and each of its threads, in
    // its own exchange) calls the same number.
    const int S = m_r.options.syncInterval > 0
                      ? int(std::max<double>(1, std::round(reg.globalCells / (double(m_P) * m_r.options.syncInterval))))
                      : 0;
    const uint64_t count = reg.end - reg.begin, parts = uint64_t(std::max(S, 1));
    for (uint64_t j = 1; j <= parts; ++j) {
      uint32_t c = reg.begin + uint32_t(count * (j - 1) / parts);
      const uint32_t stop = reg.begin + uint32_t(count * j / parts);
      if (T == 1) {
        while (c < stop) {
          tl.to(Component::Scvt);
          const uint32_t e = std::min(stop, c + block);
          while (c < e) {
            cellOrder = uint32_t(base + tree.cellPlace[c]);
            scanConvertMeshCell(fc, mesh, c, cellValue, lane.rows, sink, sc, lane.scratch);
            ++c;
            if (merge->added() >= batchLimit) break;
          }
          flushBatch();
        }
      } else {
        // (This region's cells are [reg.begin, reg.end): a later region's are not.)
        auto here = [&](uint32_t k) { return k >= reg.begin && k < stop; };
        for (uint32_t k = nextBinned(); here(k); k = nextBinned()) {
          tl.to(Component::Scvt);
          for (uint32_t n = 0; n < block && here(k); ++n, k = nextBinned()) {
            cellOrder = uint32_t(base + tree.cellPlace[k]);
            scanConvertMeshCell(fc, mesh, k, cellValue, lane.rows, sink, sc, lane.scratch);
            ++at;
            if (merge->added() >= batchLimit) break;
          }
          flushBatch();
        }
      }
      // Everything this rank sends after the checkpoint comes from later cells.
      if (S) ex->checkpoint(uint32_t(stop < reg.end ? base + tree.cellPlace[stop] : base + reg.placeWidth));
    }
    tl.to(Component::Misc);
  }
}

void Frame::finish(Lane& lane, Work& w) {
  comm::SegmentExchange* ex = lane.exchange.get();
  if (!ex) return;
  w.tl.to(Component::Copy);
  lane.merge->advance(m_me, UINT32_MAX);  // no own segments come any more
  ex->finish();  // flush, then merge until the exchange is complete
  w.tl.to(Component::Merge);
  lane.merge->releaseAll();
}

// The fragments of this thread's pixels go into its store before any
// segment, so that the merge orders every segment with them by depth: a
// segment ending at a fragment's depth continues the fragment's run, one
// starting there follows it (segments a fragment lies inside were split
// there, see emitSurfacePixel). In one order (by pixel, then distance, see
// pixel_geometry.cpp), so the image does not depend on the ranks.
void Frame::insertFragments(Lane& lane, Work& w) {
  if (m_geom.fragBegin.empty()) return;
  const ImagePartition& part = *lane.part;
  for (int y = lane.rows.next(0); y < m_H; y = lane.rows.next(y + 1))
    for (uint32_t x = 0; x < uint32_t(m_W); ++x) {
      const size_t p = size_t(y) * size_t(m_W) + x;
      const uint32_t k0 = m_geom.fragBegin[p], k1 = m_geom.fragBegin[p + 1];
      if (k0 == k1 || part.owner(x, uint32_t(y)) != m_me) continue;
      for (uint32_t k = k0; k < k1; ++k) {
        const float* c = &m_geom.fragRgba[size_t(k) * 4];
        lane.store->insert(part.local(x, uint32_t(y)), m_geom.fragZ[k], m_geom.fragZ[k], c[0], c[1], c[2], c[3]);
        ++w.fragments;
      }
    }
}

void Frame::composite(Lane& lane, Work& w) {
  w.tl.to(Component::Merge);  // the final front-to-back composite
  float* local = m_r.local.data();
  for (int y = lane.rows.next(0); y < m_H; y = lane.rows.next(y + 1)) {
    const uint32_t n = lane.part->rowCount(y), from = lane.part->rowBegin(y), to = m_part.rowBegin(y);
    if (m_geom.depthOutOpacity > 0) {
      const float thr = float(m_geom.depthOutOpacity);
      for (uint32_t i = 0; i < n; ++i) {
        float* win = &m_window[size_t(to + i) * 4];
        win[3] = lane.store->composite(from + i, local + size_t(to + i) * 4, thr, win[0], win[1], win[2]) ? 1.0f : 0.0f;
      }
    } else {
      for (uint32_t i = 0; i < n; ++i) lane.store->composite(from + i, local + size_t(to + i) * 4);
    }
    if (!m_geom.cuts) continue;
    // The opaque surface behind the volume: final = volume + (1 - volume.a) surface.
    const float* row = m_geom.surface.data() + size_t(y) * size_t(m_W) * 4;
    for (uint32_t i = 0; i < n; ++i) {
      const float* s = row + size_t(lane.part->column(y, i)) * 4;
      float* o = local + size_t(to + i) * 4;
      overInto(o, s[0], s[1], s[2], s[3]);
    }
  }
}

void Frame::collect(FrameStats& st) {
  // Cells visited, culled and clipped: with one thread, its scan's counts;
  // with several, the binning's (each cell is binned once).
  const Work& first = m_work[0];
  st.cells = first.counters.cells;
  st.nativeCells = first.counters.nativeCells;
  st.culledCells = first.counters.culled;
  st.clippedCells = first.counters.clipped;
  st.cellsBehindSurface = first.counters.cellsBehindSurface;
  if (m_work.size() > 1) {
    st.cells = st.culledCells = st.clippedCells = st.nativeCells = st.cellsBehindSurface = 0;
    for (const Work& w : m_work)
      st.cells += w.binned, st.culledCells += w.binCulled, st.clippedCells += w.binClipped, st.nativeCells += w.binNative,
          st.cellsBehindSurface += w.binBehind;
  }
  st.culledRegions = m_culledRegions;
  uint64_t primary = 0;
  double busyMax = 0, busySum = 0;
  st.threads.clear();
  for (size_t t = 0; t < m_work.size(); ++t) {
    const Work& w = m_work[t];
    const Lane& lane = m_r.lanes[t];
    const auto& k = w.counters;
    st.segments += k.segments;
    st.nativeSegments += k.nativeSegments;
    st.culledBehindSurface += k.behindSurface;
    st.fragments += w.fragments;
    st.setups += k.setups;
    primary += k.primary;
    const auto& mc = lane.store->counters();
    st.merges += mc.merges;
    st.dropped += mc.dropped;
    st.received += mc.received - w.fragments;  // (segments: the fragments were put in, not merged from cells)
    st.composited += lane.store->composited();
    st.peakRuns += std::max<uint64_t>(mc.peakRuns, w.peakHeld);
    if (lane.exchange) {
      const auto& x = lane.exchange->counters();
      st.segmentsSent += x.segmentsSent;
      st.segmentsReceived += x.segmentsReceived;
      st.messagesSent += x.messagesSent;
      st.bytesSent += x.bytesSent;
      st.blockedSends += x.blockedSends;
    }
    ThreadStats ts;
    ts.scan = w.times[size_t(Component::Scvt)];
    ts.merge = w.times[size_t(Component::Merge)];
    ts.busy = w.tl.wallSeconds() - w.times[size_t(Component::SendWait)] - w.times[size_t(Component::RecvWait)] -
              w.times[size_t(Component::SyncWait)];
    ts.setups = k.setups;
    ts.segments = k.segments;
    busyMax = std::max(busyMax, ts.busy);
    busySum += ts.busy;
    st.threads.push_back(ts);
  }
  st.duplicatedSetups = st.setups - primary;
  st.threadImbalance = busySum > 0 ? busyMax / (busySum / double(m_work.size())) : 1.0;
}

Image Frame::gather(FrameStats& st) {
  failPoint("gather", m_r.t->rank());
  Image img;
  if (!m_r.parallel) {
    img = Image(m_W, m_H);
    img.rgba = std::move(m_r.local);
    st.totalSegments = st.segments, st.maxPeakRuns = st.peakRuns;
    return img;
  }
  std::vector<float> all = m_r.t->gatherFloats(m_r.local, 0);
  if (m_me == 0) {
    img = Image(m_W, m_H);
    size_t off = 0;
    for (int r = 0; r < m_P; ++r) {
      auto px = ImagePartition::pixelsOf(m_W, m_H, m_P, r, m_r.options.interleave);
      for (size_t i = 0; i < px.size(); ++i)
        for (int c = 0; c < 4; ++c) img.rgba[size_t(px[i]) * 4 + size_t(c)] = all[off + i * 4 + size_t(c)];
      off += px.size() * 4;
    }
  }
  // Nothing is lost: every segment sent was received, every one generated merged.
  uint64_t sums[4] = {st.segments, st.segmentsSent, st.segmentsReceived, st.received};
  m_r.t->allreduce(std::span<uint64_t>(sums), ReduceOp::Sum);
  uint64_t peak = st.peakRuns;
  m_r.t->allreduce(std::span<uint64_t>(&peak, 1), ReduceOp::Max);
  st.totalSegments = sums[0], st.totalSent = sums[1], st.totalReceived = sums[2];
  st.maxPeakRuns = peak;
  if (sums[1] != sums[2] || sums[0] != sums[3])
    throw std::runtime_error("segment exchange lost segments: " + std::to_string(sums[1]) + " sent, " +
                             std::to_string(sums[2]) + " received; " + std::to_string(sums[0]) + " generated, " +
                             std::to_string(sums[3]) + " merged");
  return img;
}

}  // namespace tetvr::render
