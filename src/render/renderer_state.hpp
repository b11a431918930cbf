// What a renderer keeps from frame to frame: this rank's cells and k-d tree,
// and one Lane per thread (its rows, exchange channel, segment store and
// merge queues, reused so that their memory is not faulted in every frame).
// The frame itself is render/frame.hpp.
#pragma once
#include <memory>
#include <vector>

#include "comm/segment_exchange.hpp"
#include "partition/decomposition.hpp"
#include "partition/kd_tree.hpp"
#include "render/image_partition.hpp"
#include "render/ordered_merge.hpp"
#include "render/row_bands.hpp"
#include "render/segment_store.hpp"
#include "render/span_kernel.hpp"
#include "render/worker_pool.hpp"
#include "tetvr/renderer.hpp"
#include "view/view_transform.hpp"

namespace tetvr::render {

struct alignas(64) Lane {
  RowBands rows;
  std::unique_ptr<Transport> channel;  // P > 1: this thread's duplicate of the transport
  std::unique_ptr<comm::SegmentExchange> exchange;
  // Sized for the image: made at the first frame, again after a resize.
  std::unique_ptr<ImagePartition> part;  // this thread's pixels of this rank
  std::unique_ptr<SegmentStore> store;
  std::unique_ptr<OrderedMerge> merge;  // P > 1
  std::vector<RaySegment> scratch;      // clipped cells
};

struct RendererState {
  TetMesh mesh;
  RenderOptions options;
  SerialTransport serial;
  Transport* t = nullptr;  // never null (serial for one process)
  bool parallel = false;   // more than one rank
  partition::KdTree tree;
  partition::ScalarRoute route;
  SetupStats setup;
  SpanKernel span = nullptr;  // the span kernel of options.simd (resolved in build)
  Bounds bounds;
  std::vector<view::ProjectedNode> proj;
  std::vector<uint8_t> behind;
  std::vector<Lane> lanes;  // one per thread
  std::unique_ptr<WorkerPool> pool;
  std::vector<float> local;  // the composited owned pixels
  // Several threads: the cells binned by thread, bins[c * T + t] holding the
  // cells of chunk c (of the visiting order) that touch thread t's rows.
  std::vector<std::vector<uint32_t>> bins;
  const std::atomic<bool>* cancel = nullptr;  // Renderer::setCancelFlag
  void checkCancel() const {
    if (cancel && cancel->load(std::memory_order_relaxed)) throw Cancelled();
  }

  // `owner`: the mesh `p` views, taken (Renderer(TetMesh&&)); may be null.
  void build(const MeshPart& p, const RenderOptions& o, Transport* transport, TetMesh* owner = nullptr);
  // The threads: how many, their bands and channels.
  void startThreads();
  // Drops what is sized for the image (a new size).
  void dropImageBuffers();
};

}  // namespace tetvr::render
