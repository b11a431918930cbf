// The renderer: owns this rank's cells and the k-d tree, renders frames. With
// a transport of P > 1 ranks it is the parallel renderer of the paper: the
// image is interleaved over the ranks, segments for other ranks' pixels go
// through the asynchronous exchange, and rank 0 gathers the finished image.
//
//   tetvr::MeshPart part;                       // views of this rank's arrays
//   part.points = tetvr::ArrayView::of<double>(xyz, 3);
//   part.tets = tetvr::ArrayView::of<int64_t>(conn, 4);
//   part.pointScalars = tetvr::ArrayView::of<double>(pressure);
//   auto transport = tetvr::makeMpiTransport(comm);   // tetvr/mpi.hpp
//   tetvr::Renderer renderer(part, options, transport.get());
//   tetvr::Image img = renderer.render(camera, tf);   // full image on rank 0
//   renderer.setScalars(next);                        // a new time step
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tetvr/camera.hpp"
#include "tetvr/image.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/mesh_part.hpp"
#include "tetvr/surfaces.hpp"
#include "tetvr/transfer.hpp"
#include "tetvr/transport.hpp"

namespace tetvr {

// Which rank owns which pixel: whole rows (row y to rank y mod P) or single
// pixels, (x + y floor(sqrt P)) mod P, which spreads hot spots further.
enum class Interleave : uint8_t { Scanline, Pixel };
const char* interleaveName(Interleave i);       // "scanline", "pixel"
Interleave parseInterleave(const std::string&);  // throws InputError

// The instruction set of the span kernels (the segments of a row of pixels,
// the hot loop): Auto takes the best this CPU has (AVX2, else SSE2 on
// x86-64; the scalar kernel elsewhere). Every path gives the same image, bit
// for bit: one lane's operations are the same at every width.
enum class SimdPath : uint8_t { Auto, Scalar, SSE2, AVX2, AVX512 };
const char* simdPathName(SimdPath p);           // "auto", "scalar", "sse2", "avx2", "avx512"
SimdPath parseSimdPath(const std::string& s);   // throws InputError
// The paths this build and this CPU can run (Scalar first, Auto not listed).
std::vector<SimdPath> availableSimdPaths();
// Auto resolved for this CPU; a path it cannot run is an InputError naming those it can.
SimdPath resolveSimdPath(SimdPath p);

struct RenderOptions {
  int width = 512, height = 512;
  int regions = 64;                    // k-d tree regions
  double earlyTermination = 0.999999;  // a run this opaque hides what is behind it (1: off)
  Interleave interleave = Interleave::Scanline;
  Distribution distribution = Distribution::AsGiven;
  int bufferDepth = 0;                 // segments per message buffer; 0: defaultBufferDepth(P)
  int buffers = 2;                     // buffers per destination
  int pollInterval = 16;               // cells between polls for arrived buffers
  int syncInterval = 1000;             // cells per rank between checkpoints (0: none)
  // Threads per rank: 0 picks defaultThreadCount(). Each thread draws
  // interleaved bands of `bandRows` image rows (0: automatic, see
  // bandRowsFor); the image does not depend on either.
  int threads = 0;
  int bandRows = 0;
  SimdPath simd = SimdPath::Auto;     // the span kernels' instruction set
  // Split hexahedra, voxels, wedges and pyramids into tetrahedra (the
  // conforming split) instead of rendering each with its own interpolation.
  bool splitCells = false;

  // Throws InputError naming the setting (in the library's terms) if any is out of range.
  void validate() const;
  // The buffer depth used at P ranks: bufferDepth, or fewer, larger messages
  // for few ranks and smaller ones for many (section 6): 4000 / P in [64, 4000].
  int bufferDepthFor(int ranks) const;
  // The band height for T threads: bandRows, or about 8 bands per thread,
  // within [4, 64] rows (measured: docs/parallel.md).
  int bandRowsFor(int threads) const;
};

// What a rank's image-sized buffers take for a frame at `ranks` ranks and
// `threads` threads (segment stores, composited pixels and, on rank 0, the
// gathered image): the renderer refuses a size whose estimate exceeds the
// memory available (MemoryError, with the estimate) before allocating.
size_t estimateImageBytes(const RenderOptions& options, int ranks, int threads, bool root);
// What a renderer holds per cell of its part (cells, nodes, k-d tree,
// projected nodes, bins): before dealing the cells it refuses a part whose
// estimate plus the image's exceeds the memory available (MemoryError).
size_t estimateMeshBytes(uint64_t tets);
// The memory available to this process (Linux MemAvailable), 0 if unknown.
size_t availableMemoryBytes();

// The threads a renderer uses by default: $TETVR_THREADS if set (an
// InputError if it is not a count in [1, 1024]), else the CPUs this process
// may run on (its affinity mask, so `taskset` and `mpiexec --bind-to` are
// respected).
int defaultThreadCount();

// Where a rank's frame time went: the paper's eleven components, in seconds.
// They tile the frame's wall time (docs/stats.md).
struct FrameTimes {
  double init = 0;      // t_init: view transform, start of frame
  double scvt = 0;      // t_scvt: scan conversion of local cells
  double merge = 0;     // t_merge: merging segments, final compositing
  double misc = 0;      // t_misc: tree traversal, culling, control
  double copy = 0;      // t_copy: placing segments in output buffers
  double poll = 0;      // t_poll: checking for arrived buffers
  double send = 0;      // t_send: starting sends
  double recv = 0;      // t_recv: receiving buffers
  double sendWait = 0;  // send_wait: every buffer to a destination in flight
  double recvWait = 0;  // recv_wait: own cells done, waiting for segments
  double syncWait = 0;  // sync_wait: checkpoints, termination, gathering
  double sum() const {
    return init + scvt + merge + misc + copy + poll + send + recv + sendWait + recvWait + syncWait;
  }
};

// One thread's share of a rank's frame.
struct ThreadStats {
  double scan = 0;         // t_scvt of this thread
  double merge = 0;        // t_merge of this thread
  double busy = 0;         // its time less the waits (send, receive, sync)
  uint64_t setups = 0;     // cells it set up for rasterisation
  uint64_t segments = 0;   // segments it generated
};

// One rank's frame.
struct FrameStats {
  FrameTimes times;
  double seconds = 0;  // wall time of the frame on this rank
  // Counters, this rank.
  uint64_t cells = 0, culledCells = 0, clippedCells = 0, culledRegions = 0;
  uint64_t segments = 0;  // generated by this rank's cells
  uint64_t nativeCells = 0, nativeSegments = 0;  // of those, by hexahedra, voxels, wedges and pyramids
  // Opaque surfaces (tetvr/surfaces.hpp): segments dropped wholly behind
  // their pixel's surface before they were integrated, and cells dropped
  // whole (before set-up) behind the surfaces of every pixel they cover;
  // and the semi-transparent fragments put in this rank's pixels.
  uint64_t culledBehindSurface = 0, cellsBehindSurface = 0, fragments = 0;
  uint64_t segmentsSent = 0, segmentsReceived = 0, messagesSent = 0, bytesSent = 0, blockedSends = 0;
  uint64_t received = 0;  // merged into this rank's pixels (own and received)
  uint64_t merges = 0, dropped = 0, composited = 0, peakRuns = 0;
  uint64_t peakMemoryBytes = 0;
  // The rank's threads (the components above are their mean, plus the time
  // the first to finish waited for the last, under sync_wait).
  std::vector<ThreadStats> threads;
  uint64_t setups = 0;            // cell set-ups over the threads
  uint64_t duplicatedSetups = 0;  // set-ups of cells another thread set up too
  double threadImbalance = 1;     // max / mean of the threads' busy time
  // Over all ranks (equal to this rank's values for one rank).
  uint64_t totalSegments = 0, totalSent = 0, totalReceived = 0, maxPeakRuns = 0;
};

// What building the renderer did, on this rank.
struct SetupStats {
  double seconds = 0;           // assembly, distribution and the k-d tree
  uint64_t inputCells = 0;      // cells this rank was given
  uint64_t cells = 0;           // cells this rank draws
  uint64_t nodes = 0;           // nodes this rank holds
  uint64_t zeroVolume = 0;      // skipped input cells (this rank)
  uint64_t inverted = 0;        // re-oriented input cells (this rank)
  uint64_t selfIntersecting = 0;  // native cells whose map folds over itself (this rank; rendered as they are)
  uint64_t nativeCells = 0;     // of the cells drawn, hexahedra, voxels, wedges and pyramids (this rank)
  uint64_t bytesReceived = 0;   // cell and node records from other ranks
  uint64_t totalCells = 0;      // over all ranks
  int threads = 1;              // threads per rank
  int bandRows = 0;             // rows per band (0: one thread draws every row)
  std::string threadNote;       // why fewer threads than asked for, if so
  SimdPath simd = SimdPath::Auto;  // the span kernels' instruction set, resolved
};

class Renderer {
 public:
  // Collective over `transport` (null: one process). Each rank passes its
  // part; `options.distribution` says whether it draws those cells or the
  // round-robin share. The caller's arrays are read during the call only.
  Renderer(const MeshPart& part, const RenderOptions& options, Transport* transport = nullptr);
  // The same from a TetMesh (its nodes ordered by index, see NodeOrder::PointIndex).
  Renderer(const TetMesh& mesh, const RenderOptions& options, Transport* transport = nullptr);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Collective: renders a frame; the image is complete on rank 0 (empty elsewhere).
  Image render(const Camera& camera, const TransferFunction& tf, FrameStats* stats = nullptr);
  // Collective: the same, composited with `geometry` (tetvr/surfaces.hpp):
  // each ray stops at its opaque surface, whose colour the volume in front
  // attenuates; fragments join the merge at their depths; with
  // geometry.depthOutOpacity > 0 the image's depth is filled. Each rank
  // passes its own geometry (or none). Empty geometry: render() above, bit
  // for bit.
  Image render(const Camera& camera, const TransferFunction& tf, const FrameGeometry& geometry,
               FrameStats* stats = nullptr);
  // Collective: new values for the same cells (a time step, another field),
  // given as in the constructor's part (points or cells; the geometry views
  // may be empty). Nothing is redistributed, the k-d tree is kept.
  void setScalars(const MeshPart& values);
  // The next frames' image size.
  void setImageSize(int width, int height);
  // While *flag is true, render() stops at its next check (every few
  // thousand cells per thread, and inside every wait for other ranks) and
  // throws Cancelled; null: never. Over several ranks set it on every rank
  // (a Ctrl-C under mpiexec reaches them all), or the others wait for the
  // cancelled one. With one rank the renderer stays usable for the next
  // frame; over several, a cancelled renderer can only be destroyed.
  void setCancelFlag(const std::atomic<bool>* flag);

  const RenderOptions& options() const;
  const SetupStats& setupStats() const;
  Bounds bounds() const;            // global bounds of the mesh
  double scalarMin() const;         // global range of the rendered scalar
  double scalarMax() const;
  const std::string& field() const;
  bool cellData() const;            // the scalar is per cell (piecewise constant)
  uint64_t treeHash() const;        // the k-d tree's structure (equal on every rank)
  const TetMesh& localMesh() const; // this rank's nodes (canonical order) and cells (region order)

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

// Peak resident memory of this process in bytes (Linux VmHWM), 0 if unknown.
size_t peakResidentBytes();

}  // namespace tetvr
