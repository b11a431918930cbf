// Helpers shared by the tests: paths, and image comparisons that leave the
// rendered, reference and difference images beside the test log on failure.
#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tetvr/image.hpp"

namespace tetvr::test {

// The real datasets kept in the repository (data/, each with its PROVENANCE.md).
inline std::string dataPath(const std::string& rel) { return std::string(TETVR_DATA) + "/" + rel; }
// The meshes the build derives from data/'s raw originals (tests/CMakeLists.txt: tetvr_derived_data).
inline std::string derivedDataPath(const std::string& rel) { return std::string(TETVR_DERIVED_DATA) + "/" + rel; }
inline std::string outputPath(const std::string& name) {
  std::filesystem::create_directories(TETVR_TEST_OUTPUT);
  return std::string(TETVR_TEST_OUTPUT) + "/" + name;
}
// A fresh folder for the running test's files: outputPath(area)/<test name>
// (with its parameter), emptied first.
inline std::string testFolder(const std::string& area) {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path d = std::filesystem::path(outputPath(area)) /
                            (std::string(info->name()) + (info->value_param() ? info->value_param() : ""));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}
// Writes `text` as dir/name (bytes as given) and returns the path.
inline std::string putFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string p = dir + "/" + name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// Compares two images; on failure writes NAME.render.npy, NAME.reference.npy and NAME.diff.png.
inline ImageDiff expectImagesClose(const Image& got, const Image& want, const std::string& name, double maxAbs,
                                   double minPsnr) {
  ImageDiff d = diffImages(got, want);
  bool ok = d.maxAbs <= maxAbs && d.psnr >= minPsnr;
  EXPECT_TRUE(ok) << name << ": max abs error " << d.maxAbs << " (limit " << maxAbs << "), mean " << d.meanAbs
                  << ", PSNR " << d.psnr << " dB (limit " << minPsnr << ")";
  if (!ok) {
    writeNpy(outputPath(name + ".render.npy"), got);
    writeNpy(outputPath(name + ".reference.npy"), want);
    writeDiffPng(outputPath(name + ".diff.png"), got, want, d.maxAbs > 0 ? d.maxAbs : 1);
  }
  return d;
}

}  // namespace tetvr::test
