// Writes a TetMesh as a VTK XML UnstructuredGrid with appended raw data,
// optionally zlib-compressed (one block per array), UInt64 headers.
#include <zlib.h>

#include <fstream>

#include "tetvr/mesh.hpp"

namespace tetvr {

void writeVtu(const std::string& path, const TetMesh& mesh, bool compress) {
  struct Array {
    std::string xml;
    std::string bytes;
  };
  std::vector<Array> arrays;
  auto add = [&](const std::string& type, const std::string& name, int comps, const void* data, size_t n) {
    arrays.push_back({"<DataArray type=\"" + type + "\" Name=\"" + name + "\" NumberOfComponents=\"" +
                          std::to_string(comps) + "\" format=\"appended\" offset=\"",
                      std::string(static_cast<const char*>(data), n)});
  };
  size_t np = mesh.nodes.size(), nc = mesh.cells.size();
  std::vector<float> pts(np * 3), sc(np);
  for (size_t i = 0; i < np; ++i) {
    pts[3 * i] = mesh.nodes[i].x;
    pts[3 * i + 1] = mesh.nodes[i].y;
    pts[3 * i + 2] = mesh.nodes[i].z;
    sc[i] = mesh.nodes[i].s;
  }
  std::vector<int64_t> conn(nc * 4), offs(nc);
  std::vector<uint8_t> types(nc, 10);
  for (size_t c = 0; c < nc; ++c) {
    for (int k = 0; k < 4; ++k) conn[4 * c + k] = mesh.cells[c].v[k];
    offs[c] = int64_t(4 * (c + 1));
  }
  add("Float32", "Points", 3, pts.data(), pts.size() * 4);
  add("Int64", "connectivity", 1, conn.data(), conn.size() * 8);
  add("Int64", "offsets", 1, offs.data(), offs.size() * 8);
  add("UInt8", "types", 1, types.data(), types.size());
  add("Float32", mesh.field.empty() ? "scalar" : mesh.field, 1, sc.data(), sc.size() * 4);

  std::string appended;
  std::vector<size_t> offsets;
  for (auto& a : arrays) {
    offsets.push_back(appended.size());
    uint64_t n = a.bytes.size();
    if (!compress) {
      appended.append(reinterpret_cast<const char*>(&n), 8);
      appended += a.bytes;
      continue;
    }
    uLongf cap = compressBound(uLong(n));
    std::string z(cap, '\0');
    if (compress2(reinterpret_cast<Bytef*>(z.data()), &cap, reinterpret_cast<const Bytef*>(a.bytes.data()), uLong(n), 6) != Z_OK)
      throw std::runtime_error(path + ": zlib compression failed");
    z.resize(cap);
    uint64_t head[4] = {1, n, n, uint64_t(cap)};
    appended.append(reinterpret_cast<const char*>(head), sizeof head);
    appended += z;
  }
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path + ": cannot write file");
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\""
      << (compress ? " compressor=\"vtkZLibDataCompressor\"" : "") << ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\""
      << np << "\" NumberOfCells=\"" << nc << "\">\n<Points>\n" << arrays[0].xml << offsets[0] << "\"/>\n</Points>\n<Cells>\n";
  for (int i = 1; i <= 3; ++i) out << arrays[size_t(i)].xml << offsets[size_t(i)] << "\"/>\n";
  out << "</Cells>\n<PointData Scalars=\"" << (mesh.field.empty() ? "scalar" : mesh.field) << "\">\n"
      << arrays[4].xml << offsets[4] << "\"/>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n"
      << "<AppendedData encoding=\"raw\">\n_" << appended << "\n</AppendedData>\n</VTKFile>\n";
  if (!out) throw InputError(path + ": write failed");
}

}  // namespace tetvr
