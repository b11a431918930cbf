// The renderer: builds this rank's share of the mesh and the k-d tree, starts
// its threads (each with its rows and, over several ranks, its own exchange
// channel), and renders frames (render/frame.hpp).
#include "tetvr/renderer.hpp"

#include <sched.h>

#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <thread>

#include "render/frame.hpp"
#include "render/renderer_state.hpp"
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
  if (threads < 0 || threads > 1024) throw InputError("threads must lie in [1, 1024] (0: automatic)");
  if (bandRows < 0) throw InputError("band rows must be at least 1 (0: automatic)");
}

int RenderOptions::bufferDepthFor(int ranks) const {
  return bufferDepth > 0 ? bufferDepth : std::clamp(4000 / std::max(1, ranks), 64, 4000);
}

int RenderOptions::bandRowsFor(int threadCount) const {
  return bandRows > 0 ? bandRows : std::clamp(height / (8 * std::max(1, threadCount)), 4, 64);
}

int defaultThreadCount() {
  if (const char* env = std::getenv("TETVR_THREADS"); env && *env) {
    char* end = nullptr;
    const long n = std::strtol(env, &end, 10);
    if (*end != '\0' || n < 1 || n > 1024)
      throw InputError(std::string("TETVR_THREADS='") + env + "': expected a thread count in [1, 1024]");
    return int(n);
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

size_t estimateImageBytes(const RenderOptions& o, int ranks, int threads, bool root) {
  const double pixels = double(o.width) * double(o.height);
  const double owned = pixels / std::max(1, ranks);
  // Per owned pixel: its store head (16 bytes; the threads split the pixels,
  // so together their stores hold each once), about one run (24) and the
  // composited RGBA (16); on rank 0 the image (16) and, over several ranks,
  // the gathered pixels (16). Against the measured peak: docs/cli.md.
  const double bytes = owned * (16.0 + 24.0 + 16.0) + (root ? pixels * (ranks > 1 ? 32.0 : 16.0) : 0.0);
  (void)threads;
  return size_t(bytes);
}

void failPoint(const char* stage, int rank) {
  static const char* spec = std::getenv("TETVR_FAIL_AT");
  if (!spec) return;
  const std::string s = spec;
  const auto colon = s.find(':');
  if (colon != std::string::npos && s.compare(0, colon, stage) == 0 && std::atoi(s.c_str() + colon + 1) == rank)
    throw InputError(std::string("injected failure at ") + stage + " (TETVR_FAIL_AT)");
}

size_t estimateMeshBytes(uint64_t tets) {
  // What building a renderer and its first frame add per cell held: the
  // cell's nodes and values, its place in the k-d tree, the projected nodes
  // and the threads' bins, with a margin over the measured growth
  // (docs/cli.md, bench/memory_estimate.py).
  return size_t(std::min<double>(double(tets) * 96.0, 1e18));
}

size_t availableMemoryBytes() {
  // The least of: Linux's MemAvailable, what this process's cgroup (v2) may
  // still take (a container's or a batch job's limit), and TETVR_MEMORY_LIMIT
  // (bytes) where set.
  size_t have = 0;
  {
    std::ifstream in("/proc/meminfo");
    std::string key, unit;
    size_t kb = 0;
    while (in >> key >> kb >> unit)
      if (key == "MemAvailable:") {
        have = kb * 1024;
        break;
      }
  }
  auto lower = [&](size_t v) { have = have ? std::min(have, v) : v; };
  {
    std::ifstream max("/sys/fs/cgroup/memory.max"), cur("/sys/fs/cgroup/memory.current");
    std::string limit;
    size_t used = 0;
    if (max >> limit && limit != "max" && cur >> used) {
      const size_t l = std::strtoull(limit.c_str(), nullptr, 10);
      lower(l > used ? l - used : 1);
    }
  }
  if (const char* env = std::getenv("TETVR_MEMORY_LIMIT"); env && *env) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(env, &end, 10);
    if (*end != '\0' || v == 0) throw InputError(std::string("TETVR_MEMORY_LIMIT='") + env + "': expected a byte count");
    lower(size_t(v));
  }
  return have;
}

namespace {
std::string bytesText(size_t b) {
  char buf[32];
  const double v = double(b);
  if (v >= double(1ull << 30)) std::snprintf(buf, sizeof buf, "%.1f GiB", v / double(1ull << 30));
  else if (v >= double(1ull << 20)) std::snprintf(buf, sizeof buf, "%.1f MiB", v / double(1ull << 20));
  else std::snprintf(buf, sizeof buf, "%.0f KiB", std::ceil(v / 1024.0));
  return buf;
}

void checkImageMemory(const RenderOptions& o, int ranks, int threads, bool root) {
  const size_t need = estimateImageBytes(o, ranks, threads, root), have = availableMemoryBytes();
  if (have && need > have)
    throw MemoryError("image " + std::to_string(o.width) + "x" + std::to_string(o.height) + " needs about " +
                      bytesText(need) + " per rank (estimate), " + bytesText(have) + " are available");
}

// Before the cells are dealt: this rank's share of them (its own, or 1/P of
// all when dealt round robin) and the image, against the memory available.
void checkRunMemory(const MeshPart& p, const RenderOptions& o, Transport& t) {
  const uint64_t given = p.tets.count + p.cells.count;
  double counts[2] = {double(given), double(given)};
  t.allreduceSum({counts, 1});
  const double share = o.distribution == Distribution::RoundRobin ? counts[0] / t.size() : counts[1];
  const size_t mesh = estimateMeshBytes(uint64_t(share));
  const size_t image = estimateImageBytes(o, t.size(), 1, t.rank() == 0), have = availableMemoryBytes();
  if (have && mesh + image > have)
    throw MemoryError(std::to_string(uint64_t(share)) + " cells and a " + std::to_string(o.width) + "x" +
                      std::to_string(o.height) + " image need about " + bytesText(mesh + image) + " on rank " +
                      std::to_string(t.rank()) + " (estimate: " + bytesText(mesh) + " for the cells), " +
                      bytesText(have) + " are available");
}
}  // namespace

struct Renderer::Impl : render::RendererState {};

namespace render {

void RendererState::build(const MeshPart& p, const RenderOptions& o, Transport* transport) {
  options = o;
  t = transport ? transport : &serial;
  parallel = t->size() > 1;
  options.validate();
  setup.simd = resolveSimdPath(options.simd);  // (an InputError on every rank alike for a path the CPU lacks)
  span = spanKernel(setup.simd);
  const double t0 = t->wtime();
  allOrFail(*t, [&] { checkRunMemory(p, options, *t); });
  partition::Assembled a = partition::assemble(p, options.distribution, *t);
  if (options.splitCells) partition::splitNativeCells(a);
  mesh = std::move(a.mesh);
  route = std::move(a.route);
  setup.inputCells = p.tets.count + p.cells.count;
  setup.zeroVolume = a.report.zeroVolume;
  setup.inverted = a.report.inverted;
  setup.selfIntersecting = a.report.selfIntersecting;
  for (size_t c = 0; c < mesh.cells.size(); ++c) setup.nativeCells += !mesh.isTet(c);
  setup.cells = mesh.cells.size();
  setup.nodes = mesh.nodes.size();
  setup.bytesReceived = a.report.bytesReceived;
  double total = double(mesh.cells.size());
  t->allreduceSum({&total, 1});
  setup.totalCells = uint64_t(total);
  if (setup.totalCells == 0)  // (known on every rank: after the reduction)
    throw SharedInputError("the mesh has no cells with non-zero volume: nothing to render");
  tree = partition::buildKdTree(mesh, options.regions, *t, a.cellIds);
  for (auto& r : tree.regions) bounds.extend(r.cellBounds);
  startThreads();
  setup.seconds = t->wtime() - t0;
}

void RendererState::startThreads() {
  int T = options.threads > 0 ? options.threads : defaultThreadCount();
  if (parallel) {
    // The bands must be the same on every rank (thread t of each rank forms
    // one exchange with its peers): the fewest threads any rank has.
    double v = T;
    t->allreduceMin({&v, 1});
    if (int(v) < T) setup.threadNote = "another rank has " + std::to_string(int(v)) + " thread(s)";
    T = int(v);
    double ok = t->concurrent() ? 1 : 0;
    t->allreduceMin({&ok, 1});
    if (T > 1 && ok == 0) {
      if (options.threads > 1)
        throw InputError(std::to_string(options.threads) +
                         " threads per rank need MPI_THREAD_MULTIPLE, which the MPI library did not grant");
      setup.threadNote = "the MPI library did not grant MPI_THREAD_MULTIPLE: one thread per rank";
      T = 1;
    }
  }
  lanes.clear();
  lanes.resize(size_t(T));
  if (parallel) {
    comm::ExchangeOptions eo;
    eo.depth = options.bufferDepthFor(t->size());
    eo.buffers = options.buffers;
    for (Lane& lane : lanes) {
      lane.channel = T > 1 ? t->duplicate() : nullptr;
      Lane* l = &lane;
      lane.exchange = std::make_unique<comm::SegmentExchange>(
          lane.channel ? *lane.channel : *t, eo,
          [l](int source, const RaySegment* s, size_t n, uint32_t frontier) {
            for (size_t i = 0; i < n; ++i) l->merge->arrived(source, l->part->local(pixelX(s[i].pixel), pixelY(s[i].pixel)), s[i]);
            l->merge->advance(source, frontier);
          },
          [l] { l->merge->release(); });
    }
  }
  pool = std::make_unique<WorkerPool>(T);
  stats::secondsPerTick();  // calibrated once, here rather than in the first frame
  stats::switchCostSeconds();
  setup.threads = T;
  setup.bandRows = T > 1 ? options.bandRowsFor(T) : 0;
}

void RendererState::dropImageBuffers() {
  for (Lane& lane : lanes) {
    lane.part.reset();
    lane.store.reset();
    lane.merge.reset();
  }
}

}  // namespace render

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

void Renderer::setCancelFlag(const std::atomic<bool>* flag) {
  m_impl->cancel = flag;
  for (auto& lane : m_impl->lanes)
    if (lane.exchange) lane.exchange->setCancelFlag(flag);
}

void Renderer::setImageSize(int width, int height) {
  Impl& m = *m_impl;
  RenderOptions o = m.options;
  o.width = width, o.height = height;
  o.validate();
  if (width == m.options.width && height == m.options.height) return;
  checkImageMemory(o, m.t->size(), m.setup.threads, m.t->rank() == 0);
  m.options = o;
  m.dropImageBuffers();  // sized for the owned pixels: made anew at the next frame
  if (m.setup.threads > 1) m.setup.bandRows = o.bandRowsFor(m.setup.threads);
}

Image Renderer::render(const Camera& camera, const TransferFunction& tf, FrameStats* stats) {
  return render(camera, tf, FrameGeometry{}, stats);
}

Image Renderer::render(const Camera& camera, const TransferFunction& tf, const FrameGeometry& geometry,
                       FrameStats* stats) {
  FrameStats st;
  render::Frame frame(*m_impl, camera, tf, geometry);
  Image img = frame.run(st);
  if (stats) *stats = std::move(st);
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
