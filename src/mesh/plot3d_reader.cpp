// PLOT3D grid (XYZ) and solution (Q) files as one UnstructuredGrid of
// hexahedra, with VTK's conventions (vtkMultiBlockPLOT3DReader): points i
// fastest, then j, then k; cells in the same order, each a VTK_HEXAHEDRON
// (i,j,k) (i+1,j,k) (i+1,j+1,k) (i,j+1,k) and the same at k+1; IBLANK 0
// hides a cell that uses the point. The layout is detected in
// plot3d_layout.cpp, the derived fields made in plot3d_fields.cpp.
#include <cmath>
#include <cstdio>

#include "mesh/byte_reader.hpp"
#include "mesh/plot3d_fields.hpp"
#include "mesh/plot3d_layout.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {

using namespace mesh::plot3d;

namespace {

std::string gridName(size_t g, size_t n) { return n > 1 ? "grid " + std::to_string(g + 1) + "'s " : ""; }

// A value read from the file, required finite.
double finite(Cursor& c, const File& f, bool dbl, const char* what, size_t grid, size_t n) {
  const uint64_t at = c.offset();
  const double v = c.real(dbl);
  if (!std::isfinite(v)) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    f.fail(at, gridName(grid, n) + what + " is " + buf + " (not finite)");
  }
  return v;
}

// One grid's cells in VTK's order; the axes of one point are dropped (a 2D
// grid, or a 3D one that is one point thick, gives quads).
void addCells(UnstructuredGrid& u, const std::array<int64_t, 3>& d, int64_t base, const std::vector<int32_t>* iblank,
              bool keepBlanked, int gridId, std::vector<double>* gridIds, Plot3dGridInfo& info) {
  int axes[3], na = 0;
  const int64_t stride[3] = {1, d[0], d[0] * d[1]};
  for (int a = 0; a < 3; ++a)
    if (d[size_t(a)] > 1) axes[na++] = a;
  // The cell's corners as offsets along the kept axes, in VTK's order.
  static const int hex[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  static const int quad[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  static const int line[2][3] = {{0, 0, 0}, {1, 0, 0}};
  static const int vertex[1][3] = {{0, 0, 0}};
  const int(*corner)[3] = na == 3 ? hex : na == 2 ? quad : na == 1 ? line : vertex;
  const int nc = na == 3 ? 8 : na == 2 ? 4 : na == 1 ? 2 : 1;
  const uint8_t type = uint8_t(na == 3 ? CellType::Hexahedron : na == 2 ? CellType::Quad : na == 1 ? CellType::Line : CellType::Vertex);
  int64_t delta[8];
  for (int c = 0; c < nc; ++c) {
    delta[c] = 0;
    for (int k = 0; k < na; ++k) delta[c] += corner[c][k] * stride[axes[k]];
  }
  const int64_t ci = d[0] > 1 ? d[0] - 1 : 1, cj = d[1] > 1 ? d[1] - 1 : 1, ck = d[2] > 1 ? d[2] - 1 : 1;
  for (int64_t k = 0; k < ck; ++k)
    for (int64_t j = 0; j < cj; ++j)
      for (int64_t i = 0; i < ci; ++i) {
        const int64_t origin = i + j * d[0] + k * d[0] * d[1];
        bool blanked = false;
        if (iblank)
          for (int c = 0; c < nc; ++c) blanked |= (*iblank)[size_t(origin + delta[c])] == 0;
        ++info.cells;
        if (blanked) ++info.blankedCells;
        if (blanked && !keepBlanked) continue;
        for (int c = 0; c < nc; ++c) u.connectivity.push_back(base + origin + delta[c]);
        u.offsets.push_back(int64_t(u.connectivity.size()));
        u.types.push_back(type);
        if (gridIds) gridIds->push_back(gridId);
      }
}

}  // namespace

bool isPlot3dPath(const std::string& path) {
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos) return false;
  std::string ext = path.substr(dot);
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".xyz" || ext == ".x" || ext == ".g" || ext == ".bin" || ext == ".p3d";
}

UnstructuredGrid readPlot3d(const std::string& xyzPath, const std::string& qPath, const Plot3dOptions& opt,
                            Plot3dInfo* infoOut) {
  if (!(opt.gamma > 1.0) || !std::isfinite(opt.gamma))
    throw InputError("PLOT3D gamma " + std::to_string(opt.gamma) + ": expected a finite value above 1");
  if (!(opt.gasConstant > 0.0) || !std::isfinite(opt.gasConstant))
    throw InputError("PLOT3D gas constant " + std::to_string(opt.gasConstant) + ": expected a finite value above 0");
  File xyz(xyzPath, mesh::readFileBytes(xyzPath));
  const GridLayout L = detectGridLayout(xyz);
  const bool dbl = L.doublePrecision;
  const int nd = L.dimensions, prec = dbl ? 8 : 4;
  const size_t ng = L.dims.size();

  Plot3dInfo info;
  info.bigEndian = xyz.bigEndian, info.recordMarkers = xyz.markers, info.multiGrid = L.multiGrid;
  info.doublePrecision = dbl, info.iblank = L.iblank, info.dimensions = nd;
  info.grids.resize(ng);

  // Every grid's record is in the file before anything is allocated for it.
  uint64_t totalPoints = 0;
  std::vector<Record> records;
  {
    uint64_t off = L.dataOffset;
    for (size_t g = 0; g < ng; ++g) {
      const uint64_t pts = L.points(g);
      records.push_back(readRecord(xyz, off, pts * uint64_t(nd * prec + (L.iblank ? 4 : 0)),
                                   gridName(g, ng) + (L.iblank ? "coordinates and IBLANK" : "coordinates")));
      off = records.back().end;
      totalPoints += pts;
    }
  }
  if (totalPoints >= (uint64_t(1) << 32))
    xyz.fail(L.dataOffset, std::to_string(totalPoints) + " points: more than 2^32 are not supported");

  UnstructuredGrid u;
  u.source = xyzPath;
  u.points.resize(3 * totalPoints, 0.0);
  std::vector<double> iblankAll, gridIds;
  if (L.iblank) iblankAll.resize(totalPoints);
  std::vector<int32_t> iblank;
  int64_t base = 0;
  for (size_t g = 0; g < ng; ++g) {
    const uint64_t pts = L.points(g);
    Cursor c(xyz, records[g]);
    static const char* coord[3] = {"an x coordinate", "a y coordinate", "a z coordinate"};
    for (int a = 0; a < nd; ++a)
      for (uint64_t p = 0; p < pts; ++p) u.points[3 * (uint64_t(base) + p) + uint64_t(a)] = finite(c, xyz, dbl, coord[a], g, ng);
    if (L.iblank) {
      iblank.resize(pts);
      for (uint64_t p = 0; p < pts; ++p) iblankAll[uint64_t(base) + p] = iblank[p] = c.integer();
    }
    const auto& d = L.dims[g];
    Plot3dGridInfo& gi = info.grids[g];
    for (int a = 0; a < 3; ++a) gi.dims[a] = d[size_t(a)];
    addCells(u, d, base, L.iblank ? &iblank : nullptr, opt.keepBlankedCells, int(g), ng > 1 ? &gridIds : nullptr, gi);
    base += int64_t(pts);
  }

  if (!qPath.empty()) {
    File q(qPath, mesh::readFileBytes(qPath));
    uint64_t off = detectQLayout(q, L);
    info.hasQ = true, info.qBigEndian = q.bigEndian, info.qRecordMarkers = q.markers;
    QFields fields(totalPoints);
    base = 0;
    for (size_t g = 0; g < ng; ++g) {
      const uint64_t pts = L.points(g);
      const Record head = readRecord(q, off, uint64_t(4 * prec), gridName(g, ng) + "header (fsmach, alpha, re, time)");
      Cursor h(q, head);
      Plot3dGridInfo& gi = info.grids[g];
      gi.fsmach = h.real(dbl), gi.alpha = h.real(dbl), gi.re = h.real(dbl), gi.time = h.real(dbl);
      const Record data = readRecord(q, head.end, pts * uint64_t((nd + 2) * prec),
                                     gridName(g, ng) + "solution (density, momentum, stagnation energy)");
      Cursor c(q, data);
      const uint64_t b = uint64_t(base);
      for (uint64_t p = 0; p < pts; ++p) fields.density[b + p] = finite(c, q, dbl, "a density", g, ng);
      static const char* mom[3] = {"an x momentum", "a y momentum", "a z momentum"};
      for (int a = 0; a < nd; ++a)
        for (uint64_t p = 0; p < pts; ++p) fields.momentum[3 * (b + p) + uint64_t(a)] = finite(c, q, dbl, mom[a], g, ng);
      for (uint64_t p = 0; p < pts; ++p) fields.energy[b + p] = finite(c, q, dbl, "a stagnation energy", g, ng);
      off = data.end;
      base += int64_t(pts);
    }
    info.qTrailingBytes = q.size() - off;
    addQFields(u, std::move(fields), opt.gamma, opt.gasConstant);
  }
  if (L.iblank) u.pointData.push_back(DataArray{"IBlank", 1, std::move(iblankAll)});
  if (ng > 1) u.cellData.push_back(DataArray{"GridId", 1, std::move(gridIds)});
  if (infoOut) *infoOut = std::move(info);
  return u;
}

}  // namespace tetvr
