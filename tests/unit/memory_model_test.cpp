// The scale model's memory (MemoryModel, `tetvr simulate`) against a
// measured run: the set-up of a 400K-tet wing in this process, its peak
// resident memory (Linux VmHWM, reset at the set-up's start) over what was
// resident before. The model's coefficients were fitted on the CLI's stage
// peaks of other meshes (1M and 10M cells), so this run checks them where
// they were not fitted; the mesh given to the renderer is already resident
// here (in the CLI it counts in the set-up's figure), so it is taken off.
#include <gtest/gtest.h>
#include <malloc.h>

#include <fstream>
#include <string>

#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/scale_model.hpp"

using namespace tetvr;

namespace {
double residentBytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return double(std::stoull(line.substr(6))) * 1024;
  return 0;
}
// A sanitizer's shadow memory and quarantine inflate the resident size the
// model is compared with: no measurement there.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

}  // namespace

TEST(MemoryModel, SetUpPeakMatchesAMeasuredRun) {
  if (kSanitized) GTEST_SKIP() << "resident memory under a sanitizer is not the program's";
  TetMesh mesh = generateWing(400000);
  const double cells = double(mesh.cells.size()), nodes = double(mesh.nodes.size());
  malloc_trim(0);  // (what generating freed goes back, so it is not reused unseen)
  RenderOptions o;
  o.width = o.height = 16;
  o.threads = 2;
  const double before = residentBytes();
  if (before == 0) GTEST_SKIP() << "no /proc/self/status";
  Renderer r(std::move(mesh), o);
  const double peak = double(r.setupStats().peakBytes);
  ASSERT_GT(peak, 0) << "no VmHWM";
  const MemoryModel m;
  const double want = m.setupPerCell * cells + m.setupPerNode * nodes - double(sizeof(Cell)) * cells -
                      double(sizeof(Node)) * nodes;
  const double got = peak - before;
  RecordProperty("measured_bytes", std::to_string(got));
  RecordProperty("predicted_bytes", std::to_string(want));
  EXPECT_GT(got, 0.6 * want) << "measured " << got / 1e6 << " MB, predicted " << want / 1e6 << " MB";
  EXPECT_LT(got, 1.5 * want) << "measured " << got / 1e6 << " MB, predicted " << want / 1e6 << " MB";
}
