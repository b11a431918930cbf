// Writes a mesh (any file tetvr reads; a PLOT3D grid with its --q) as a
// one-piece .vtu in a chosen layout, for the cooperative-reading tests
// (coop_read_check.sh): appended raw, or zlib in blocks of BLOCK bytes (as
// VTK's writer does, 32 KiB by default), every array as read (points and
// data Float64, connectivity and offsets Int64, types UInt8). The writer is
// this file's own, not tetvr's (which writes one zlib block per array).
//   tetvr_coop_vtu_writer IN OUT raw|zlib:BLOCK [Q]
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "tetvr/mesh.hpp"

namespace {

template <class T>
std::string bytesOf(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

std::string encode(const std::string& data, size_t block) {
  auto u64 = [](uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), 8); };
  if (!block) return u64(data.size()) + data;
  std::vector<uint64_t> head{0, block, 0};
  std::string blocks;
  for (size_t at = 0; at < data.size(); at += block) {
    const size_t n = std::min(block, data.size() - at);
    uLongf cap = compressBound(uLong(n));
    std::string z(cap, '\0');
    if (compress2(reinterpret_cast<Bytef*>(z.data()), &cap, reinterpret_cast<const Bytef*>(data.data() + at), uLong(n), 6) != Z_OK)
      throw std::runtime_error("zlib failed");
    z.resize(cap);
    blocks += z;
    head.push_back(cap);
    ++head[0];
    head[2] = n == block ? 0 : n;
  }
  return bytesOf(head) + blocks;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: tetvr_coop_vtu_writer IN OUT raw|zlib:BLOCK [Q]\n";
    return 2;
  }
  try {
    const std::string in = argv[1], out = argv[2], mode = argv[3];
    const size_t block = mode == "raw" ? 0 : std::stoul(mode.substr(5));
    const tetvr::UnstructuredGrid g = argc > 4 ? tetvr::readPlot3d(in, argv[4]) : tetvr::readMesh(in);
    std::string xml = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\""
                      " header_type=\"UInt64\"" + std::string(block ? " compressor=\"vtkZLibDataCompressor\"" : "") +
                      ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" + std::to_string(g.pointCount()) +
                      "\" NumberOfCells=\"" + std::to_string(g.cellCount()) + "\">\n";
    std::string appended;
    auto array = [&](const std::string& type, const std::string& name, int comps, const std::string& data) {
      xml += "<DataArray type=\"" + type + "\" Name=\"" + name + "\" NumberOfComponents=\"" + std::to_string(comps) +
             "\" format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\"/>\n";
      appended += encode(data, block);
    };
    xml += "<PointData>\n";
    for (auto& a : g.pointData) array("Float64", a.name, a.components, bytesOf(a.values));
    xml += "</PointData>\n<CellData>\n";
    for (auto& a : g.cellData) array("Float64", a.name, a.components, bytesOf(a.values));
    xml += "</CellData>\n<Points>\n";
    array("Float64", "Points", 3, bytesOf(g.points));
    xml += "</Points>\n<Cells>\n";
    array("Int64", "connectivity", 1, bytesOf(g.connectivity));
    std::vector<int64_t> ends(g.offsets.begin() + 1, g.offsets.end());
    array("Int64", "offsets", 1, bytesOf(ends));
    array("UInt8", "types", 1, bytesOf(g.types));
    xml += "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_" + appended +
           "\n</AppendedData>\n</VTKFile>\n";
    std::ofstream f(out, std::ios::binary);
    f << xml;
    if (!f) throw std::runtime_error(out + ": cannot write");
  } catch (const std::exception& e) {
    std::cerr << "tetvr_coop_vtu_writer: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
