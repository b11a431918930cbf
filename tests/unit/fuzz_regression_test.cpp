// Every input the fuzzers found (tests/data/fuzz/<target>/, see
// scripts/fuzz.sh) once crashed a reader, hung it, or made it allocate
// without bound; each must now give a clean error (or a mesh), run under the
// sanitizers too (make test-asan).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fuzz/multi_file_input.hpp"
#include "tetvr/camera.hpp"
#include "tetvr/image.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/transfer.hpp"
#include "tetvr/types.hpp"

using namespace tetvr;

TEST(FuzzFindings, EachGivesACleanError) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(TETVR_TEST_DATA) / "fuzz";
  int files = 0;
  for (const auto& dir : fs::directory_iterator(root)) {
    const std::string target = dir.path().filename().string();
    for (const auto& f : fs::directory_iterator(dir.path())) {
      const std::string path = f.path().string();
      SCOPED_TRACE(path);
      ++files;
      std::ifstream in(path, std::ios::binary);
      std::stringstream ss;
      ss << in.rdbuf();
      // The pvtu and pvd findings are sets of files in one (fuzz/multi_file_input.hpp):
      // the message names one of them, in the folder they are unpacked to.
      const fs::path set = fs::path(TETVR_TEST_OUTPUT) / ("fuzz_" + target + "_" + f.path().filename().string());
      std::string named = f.path().filename().string();
      try {
        if (target == "vtk") tetrahedralize(readVtkLegacy(path), {});
        else if (target == "vtu") tetrahedralize(readVtu(path), {});
        else if (target == "off") tetrahedralize(readOff(path), {});
        else if (target == "pvtu") named = set.string(), fuzz::readPvtuSet(fuzz::unpackFiles(ss.str(), set, "index.pvtu"));
        else if (target == "pvd") named = set.string(), fuzz::readPvdSet(fuzz::unpackFiles(ss.str(), set, "series.pvd"));
        else if (target == "camera") parseCamera(ss.str(), path);
        else if (target == "tf") parseTransferFunction(ss.str(), path);
        else if (target == "npy") readNpy(path);
        else ADD_FAILURE() << "unknown fuzz target folder " << target;
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(named), std::string::npos)
            << "the message names the file: " << e.what();
      } catch (const IoError&) {
      } catch (const MemoryError&) {
      }
    }
  }
  EXPECT_GT(files, 0);
}
