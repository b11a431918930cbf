// The multi-file inputs of the .pvtu and .pvd fuzz targets: one byte string
// holds an index and the files it points at, cut at lines "#FILE#". Part 0
// is the index (index.pvtu, series.pvd); part k >= 1 is p<k-1>.vtu, unless
// it starts with a line "name:NAME" (letters, digits, '.', '_' only), which
// lets a .pvd point at a .pvtu and its pieces. The parts are written to a
// fresh folder and read through the same paths `tetvr render` (readMeshShare,
// series checks) and `tetvr info` / tetvr.read (readPvtu) use. Shared by the
// harness (fuzz_target.cpp) and the unit test that replays the findings.
#pragma once
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "tetvr/mesh.hpp"
#include "tetvr/mesh_share.hpp"
#include "tetvr/transport.hpp"

namespace tetvr::fuzz {

inline constexpr std::string_view kFileSeparator = "\n#FILE#\n";

// Writes the parts into `dir` (emptied first); returns the index's path.
inline std::string unpackFiles(std::string_view data, const std::filesystem::path& dir, const char* indexName) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  std::vector<std::string_view> parts;
  for (size_t a = 0;;) {
    size_t b = data.find(kFileSeparator, a);
    parts.push_back(data.substr(a, b == std::string_view::npos ? std::string_view::npos : b - a));
    if (b == std::string_view::npos || parts.size() == 16) break;
    a = b + kFileSeparator.size();
  }
  for (size_t k = 0; k < parts.size(); ++k) {
    std::string name = k == 0 ? indexName : "p" + std::to_string(k - 1) + ".vtu";
    std::string_view body = parts[k];
    if (k > 0 && body.substr(0, 5) == "name:") {
      const size_t nl = body.find('\n');
      std::string want(body.substr(5, nl == std::string_view::npos ? std::string_view::npos : nl - 5));
      bool ok = !want.empty() && want.size() <= 32 && want[0] != '.';
      for (char c : want) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_');
      if (ok && want != indexName) name = want;
      body = nl == std::string_view::npos ? std::string_view() : body.substr(nl + 1);
    }
    std::ofstream(dir / name, std::ios::binary).write(body.data(), std::streamsize(body.size()));
  }
  return (dir / indexName).string();
}

// Everything a user's run does with a .pvtu: the one-process read (info,
// tetvr.read, the viewer) and the renderer's collective read.
inline void readPvtuSet(const std::string& index) {
  readPvtu(index);
  SerialTransport t;
  readMeshShare(index, ReadOptions{}, t);
}

// A .pvd series as `tetvr render` reads it: its files in time order, every
// step after the first read with the first step's field and checked to hold
// the same mesh (at most 4 steps).
inline void readPvdSet(const std::string& index) {
  SerialTransport t;
  const std::vector<std::string> files = seriesFiles({index});
  SeriesReader series(ReadOptions{}, t);
  for (size_t k = 0; k < files.size() && k < 4; ++k) series.read(files[k]);
}

}  // namespace tetvr::fuzz
