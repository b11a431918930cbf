// libFuzzer harnesses for every reader and parser (docs/testing: `make
// fuzz-smoke`, `make fuzz`). One source, one executable per target
// (TETVR_FUZZ_TARGET): the bytes are written to a file with the reader's
// extension (the readers take paths) or parsed as text; for pvtu and pvd they
// hold an index and the files it lists (multi_file_input.hpp), read as
// `tetvr render` and `tetvr info` read them. Input errors
// (InputError, IoError, MemoryError) are the expected outcome of bad bytes;
// anything else (a crash, a sanitizer report, another exception) is a finding.
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>

#include "multi_file_input.hpp"
#include "tetvr/camera.hpp"
#include "tetvr/image.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/transfer.hpp"
#include "tetvr/types.hpp"

namespace {

std::string scratch(const char* ext) {
  static const std::string dir = [] {
    const char* d = std::getenv("TMPDIR");
    return std::string(d && *d ? d : "/tmp");
  }();
  return dir + "/tetvr_fuzz_" + std::to_string(::getpid()) + ext;
}

std::string toFile(const uint8_t* data, size_t size, const char* ext) {
  const std::string path = scratch(ext);
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

using namespace tetvr;

void run(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string target = TETVR_FUZZ_TARGET;
  if (target == "vtk") {
    auto g = readVtkLegacy(toFile(data, size, ".vtk"));
    tetrahedralize(g, {});
  } else if (target == "vtu") {
    auto g = readVtu(toFile(data, size, ".vtu"));
    tetrahedralize(g, {});
  } else if (target == "off") {
    auto g = readOff(toFile(data, size, ".off"));
    tetrahedralize(g, {});
  } else if (target == "pvtu") {
    fuzz::readPvtuSet(fuzz::unpackFiles(text, scratch("_set"), "index.pvtu"));
  } else if (target == "pvd") {
    fuzz::readPvdSet(fuzz::unpackFiles(text, scratch("_set"), "series.pvd"));
  } else if (target == "camera") {
    parseCamera(text, "camera.json");
  } else if (target == "tf") {
    parseTransferFunction(text, "tf.json");
  } else if (target == "npy") {
    readNpy(toFile(data, size, ".npy"));
  } else if (target == "plot3d") {
    // A grid and a solution file in one input: a little-endian uint32 gives
    // the grid's length, the solution is the rest (absent if empty).
    uint32_t n = 0;
    if (size >= 4) n = uint32_t(data[0]) | uint32_t(data[1]) << 8 | uint32_t(data[2]) << 16 | uint32_t(data[3]) << 24;
    const size_t body = size >= 4 ? size - 4 : 0, gridBytes = std::min<size_t>(n, body);
    const std::string xyz = toFile(data + (size >= 4 ? 4 : 0), gridBytes, ".xyz");
    const std::string q = body > gridBytes ? toFile(data + 4 + gridBytes, body - gridBytes, ".q") : "";
    auto g = readPlot3d(xyz, q);
    tetrahedralize(g, {});
  } else {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    run(data, size);
  } catch (const tetvr::InputError&) {
  } catch (const tetvr::IoError&) {
  } catch (const tetvr::MemoryError&) {
  }
  return 0;
}
