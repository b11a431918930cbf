// tetvr split: a grid as N piece files and the .pvtu that lists them.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <numeric>

#include "io/output_file.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {

std::string xmlAttribute(const std::string& s);  // (vtu_writer.cpp)

std::vector<std::string> pvtuPieceFiles(const std::string& pvtuPath, int pieces) {
  const auto slash = pvtuPath.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : pvtuPath.substr(0, slash + 1);
  std::string stem = pvtuPath.substr(dir.size());
  if (stem.size() > 5 && stem.substr(stem.size() - 5) == ".pvtu") stem.resize(stem.size() - 5);
  std::vector<std::string> out;
  for (int p = 0; p < pieces; ++p) out.push_back(dir + stem + "_" + std::to_string(p) + ".vtu");
  return out;
}

void writePvtu(const std::string& pvtuPath, const UnstructuredGrid& g, int pieces, SplitMode mode) {
  if (pieces < 1) throw InputError("pieces must be at least 1");
  const size_t nc = g.cellCount(), np = g.pointCount();
  if (size_t(pieces) > std::max<size_t>(nc, 1)) throw InputError("more pieces than cells");
  std::vector<int> pieceOf(nc);
  if (mode == SplitMode::RoundRobin) {
    for (size_t c = 0; c < nc; ++c) pieceOf[c] = int(c % size_t(pieces));
  } else {
    Bounds b;
    for (size_t i = 0; i < np; ++i) b.extend(g.point(i));
    const Vec3 ext = b.hi - b.lo;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : ext.y >= ext.z ? 1 : 2;
    std::vector<double> key(nc);
    for (size_t c = 0; c < nc; ++c) {
      double s = 0;
      for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) s += g.points[3 * size_t(g.connectivity[size_t(k)]) + size_t(axis)];
      key[c] = s / double(std::max<int64_t>(1, g.offsets[c + 1] - g.offsets[c]));
    }
    std::vector<size_t> order(nc);
    std::iota(order.begin(), order.end(), size_t(0));
    std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return key[x] < key[y]; });
    for (size_t i = 0; i < nc; ++i) pieceOf[order[i]] = int(i * size_t(pieces) / nc);
  }
  const std::vector<std::string> files = pvtuPieceFiles(pvtuPath, pieces);
  std::vector<std::string> names;
  std::vector<int64_t> local(np, -1);
  for (int p = 0; p < pieces; ++p) {
    UnstructuredGrid part;
    std::vector<int64_t> ids;
    std::vector<size_t> cells;
    for (size_t c = 0; c < nc; ++c)
      if (pieceOf[c] == p) cells.push_back(c);
    for (size_t c : cells)
      for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) {
        const size_t v = size_t(g.connectivity[size_t(k)]);
        if (local[v] < 0) local[v] = int64_t(ids.size()), ids.push_back(int64_t(v));
      }
    std::sort(ids.begin(), ids.end());  // the piece's points in global order
    for (size_t i = 0; i < ids.size(); ++i) local[size_t(ids[i])] = int64_t(i);
    for (int64_t v : ids)
      for (int a = 0; a < 3; ++a) part.points.push_back(g.points[3 * size_t(v) + size_t(a)]);
    for (size_t c : cells) {
      part.types.push_back(g.types[c]);
      for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) part.connectivity.push_back(local[size_t(g.connectivity[size_t(k)])]);
      part.offsets.push_back(int64_t(part.connectivity.size()));
    }
    for (auto& a : g.pointData) {
      DataArray d{a.name, a.components, {}};
      for (int64_t v : ids)
        for (int k = 0; k < a.components; ++k) d.values.push_back(a.values[size_t(v) * size_t(a.components) + size_t(k)]);
      part.pointData.push_back(std::move(d));
    }
    for (auto& a : g.cellData) {
      DataArray d{a.name, a.components, {}};
      for (size_t c : cells)
        for (int k = 0; k < a.components; ++k) d.values.push_back(a.values[c * size_t(a.components) + size_t(k)]);
      part.cellData.push_back(std::move(d));
    }
    for (int64_t v : ids) local[size_t(v)] = -1;
    const std::string& file = files[size_t(p)];
    names.push_back(file.find('/') == std::string::npos ? file : file.substr(file.find_last_of('/') + 1));
    writeGridVtu(file, part, &ids);
  }
  io::writeAtomically(pvtuPath, [&](const std::string& target) {
  std::ofstream out(target);
  if (!out) throw IoError(pvtuPath + ": cannot write (" + std::strerror(errno) + ")");
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n<PUnstructuredGrid GhostLevel=\"0\">\n<PPoints>\n"
         "<PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n</PPoints>\n"
         "<PPointData GlobalIds=\"GlobalNodeIds\">\n";
  for (auto& a : g.pointData)
    out << "<PDataArray type=\"Float64\" Name=\"" << xmlAttribute(a.name) << "\" NumberOfComponents=\"" << a.components << "\"/>\n";
  out << "<PDataArray type=\"Int64\" Name=\"GlobalNodeIds\" NumberOfComponents=\"1\"/>\n</PPointData>\n<PCellData>\n";
  for (auto& a : g.cellData)
    out << "<PDataArray type=\"Float64\" Name=\"" << xmlAttribute(a.name) << "\" NumberOfComponents=\"" << a.components << "\"/>\n";
  out << "</PCellData>\n";
  for (auto& n : names) out << "<Piece Source=\"" << xmlAttribute(n) << "\"/>\n";
  out << "</PUnstructuredGrid>\n</VTKFile>\n";
  out.flush();
  out.close();
  if (!out) throw IoError(pvtuPath + ": write failed (" + std::strerror(errno) + ")");
  });
}

}  // namespace tetvr
