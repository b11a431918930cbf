// Writes VTK XML UnstructuredGrids with appended raw data, optionally
// zlib-compressed (in 32 KiB blocks, as VTK writes), UInt64 headers.
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "io/output_file.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {

// An array name as an XML attribute value (a name may hold any character).
std::string xmlAttribute(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\n': o += "&#10;"; break;
      case '\t': o += "&#9;"; break;
      case '\r': o += "&#13;"; break;
      default: o += c;
    }
  }
  return o;
}

namespace {

constexpr uint64_t kBlock = 32768;  // uncompressed bytes per zlib block (VTK's default)

class VtuWriter {
 public:
  template <class T>
  void add(const std::string& section, const std::string& type, const std::string& name, int comps,
           const std::vector<T>& v) {
    m_arrays.push_back({section, "<DataArray type=\"" + type + "\" Name=\"" + xmlAttribute(name) + "\" NumberOfComponents=\"" +
                                     std::to_string(comps) + "\" format=\"appended\" offset=\"",
                        std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T))});
  }
  void write(const std::string& path, size_t np, size_t nc, bool compress, const std::string& pointAttrs) {
    std::string appended;
    std::vector<size_t> offsets;
    for (auto& a : m_arrays) {
      offsets.push_back(appended.size());
      uint64_t n = a.bytes.size();
      if (!compress) {
        appended.append(reinterpret_cast<const char*>(&n), 8);
        appended += a.bytes;
        continue;
      }
      // Blocks of kBlock bytes, as VTK writes them: a reader (tetvr's own
      // under mpiexec, each rank its share) inflates only the blocks it needs.
      const uint64_t blocks = n == 0 ? 1 : (n + kBlock - 1) / kBlock;
      std::vector<uint64_t> head = {blocks, n == 0 ? 0 : kBlock, n % kBlock};  // (0: the last block is whole)
      std::string z;
      for (uint64_t b = 0; b < blocks; ++b) {
        const uint64_t first = b * kBlock, size = std::min<uint64_t>(kBlock, n - first);
        uLongf cap = compressBound(uLong(size));
        const size_t at = z.size();
        z.resize(at + cap);
        if (compress2(reinterpret_cast<Bytef*>(z.data() + at), &cap, reinterpret_cast<const Bytef*>(a.bytes.data() + first),
                      uLong(size), 6) != Z_OK)
          throw std::runtime_error(path + ": zlib compression failed");
        z.resize(at + cap);
        head.push_back(uint64_t(cap));
      }
      appended.append(reinterpret_cast<const char*>(head.data()), head.size() * sizeof(uint64_t));
      appended += z;
    }
    // Written beside the target and renamed into place (io/output_file.hpp).
    io::writeAtomically(path, [&](const std::string& target) { writeTo(target, path, np, nc, compress, pointAttrs, appended, offsets); });
  }

 private:
  void writeTo(const std::string& target, const std::string& path, size_t np, size_t nc, bool compress,
               const std::string& pointAttrs, const std::string& appended, const std::vector<size_t>& offsets) {
    std::ofstream out(target, std::ios::binary);
    if (!out) throw IoError(path + ": cannot write (" + std::strerror(errno) + ")");
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
           "header_type=\"UInt64\""
        << (compress ? " compressor=\"vtkZLibDataCompressor\"" : "") << ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\""
        << np << "\" NumberOfCells=\"" << nc << "\">\n";
    for (const char* sec : {"Points", "Cells", "PointData", "CellData"}) {
      out << "<" << sec << (std::string(sec) == "PointData" ? pointAttrs : "") << ">\n";
      for (size_t i = 0; i < m_arrays.size(); ++i)
        if (m_arrays[i].section == sec) out << m_arrays[i].xml << offsets[i] << "\"/>\n";
      out << "</" << sec << ">\n";
    }
    out << "</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_" << appended << "\n</AppendedData>\n</VTKFile>\n";
    out.flush();
    out.close();
    if (!out) throw IoError(path + ": write failed (" + std::strerror(errno) + ")");
  }

  struct Array {
    std::string section, xml, bytes;
  };
  std::vector<Array> m_arrays;
};

}  // namespace

void writeVtu(const std::string& path, const TetMesh& mesh, bool compress, const std::vector<PointTag>& tags) {
  size_t np = mesh.nodes.size(), nc = mesh.cells.size();
  std::vector<float> pts(np * 3), sc(np);
  for (size_t i = 0; i < np; ++i) {
    pts[3 * i] = mesh.nodes[i].x;
    pts[3 * i + 1] = mesh.nodes[i].y;
    pts[3 * i + 2] = mesh.nodes[i].z;
    sc[i] = mesh.nodes[i].s;
  }
  std::vector<int64_t> conn, offs(nc);
  std::vector<uint8_t> types(nc, 10);
  conn.reserve(nc * 4);
  for (size_t c = 0; c < nc; ++c) {
    // Native cells in VTK's node order: a voxel (stored in hexahedron
    // order) as the hexahedron it is, a wedge or pyramid from its slots.
    uint32_t v[8];
    const int n = mesh.cellNodes(c, v);
    const int type = mesh.isTet(c) ? 10 : mesh.cellTypes[c] == 11 ? 12 : mesh.cellTypes[c];
    static constexpr int kWedge[6] = {0, 1, 2, 4, 5, 6};
    if (type == 13) for (int k : kWedge) conn.push_back(v[k]);
    else for (int k = 0; k < (type == 14 ? 5 : n); ++k) conn.push_back(v[k]);
    types[c] = uint8_t(type);
    offs[c] = int64_t(conn.size());
  }
  const std::string name = mesh.field.empty() ? "scalar" : mesh.field;
  VtuWriter w;
  w.add("Points", "Float32", "Points", 3, pts);
  w.add("Cells", "Int64", "connectivity", 1, conn);
  w.add("Cells", "Int64", "offsets", 1, offs);
  w.add("Cells", "UInt8", "types", 1, types);
  if (mesh.cellScalars.empty()) w.add("PointData", "Float32", name, 1, sc);
  else w.add("CellData", "Float32", name, 1, mesh.cellScalars);
  for (const PointTag& t : tags) {
    if (t.values.size() != np) throw InputError("writeVtu: point array '" + t.name + "' has " + std::to_string(t.values.size()) + " values for " + std::to_string(np) + " nodes");
    w.add("PointData", "UInt8", t.name, 1, t.values);
  }
  w.write(path, np, nc, compress, mesh.cellScalars.empty() ? " Scalars=\"" + xmlAttribute(name) + "\"" : "");
}

void writeGridVtu(const std::string& path, const UnstructuredGrid& g, const std::vector<int64_t>* ids) {
  VtuWriter w;
  w.add("Points", "Float64", "Points", 3, g.points);
  w.add("Cells", "Int64", "connectivity", 1, g.connectivity);
  std::vector<int64_t> offs(g.offsets.begin() + 1, g.offsets.end());
  w.add("Cells", "Int64", "offsets", 1, offs);
  w.add("Cells", "UInt8", "types", 1, g.types);
  for (auto& a : g.pointData) w.add("PointData", "Float64", a.name, a.components, a.values);
  if (ids) w.add("PointData", "Int64", "GlobalNodeIds", 1, *ids);
  for (auto& a : g.cellData) w.add("CellData", "Float64", a.name, a.components, a.values);
  w.write(path, g.pointCount(), g.cellCount(), true, ids ? " GlobalIds=\"GlobalNodeIds\"" : "");
}

}  // namespace tetvr
