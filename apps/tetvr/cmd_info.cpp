// tetvr info MESH: counts, cell types, fields with ranges, bounds, degenerate
// and inverted cells, coincident points.
#include <cmath>
#include <cstring>
#include <iostream>
#include <unordered_set>

#include "commands.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr::cli {

namespace {

// What a PLOT3D grid and solution hold, as VTK's reader would detect it.
void printPlot3d(const Plot3dInfo& p, const std::string& q) {
  auto layout = [](bool big, bool markers) {
    return std::string(big ? "big" : "little") + "-endian, " + (markers ? "Fortran records" : "no record markers");
  };
  std::cout << "PLOT3D: " << p.grids.size() << " grid" << (p.grids.size() > 1 ? "s" : "") << " ("
            << (p.multiGrid ? "multi-grid" : "single-grid") << " file), " << p.dimensions << "D, "
            << (p.doublePrecision ? "double" : "single") << " precision, " << (p.iblank ? "IBLANK" : "no IBLANK") << ", "
            << layout(p.bigEndian, p.recordMarkers) << "\n";
  if (p.hasQ)
    std::cout << "  solution " << q << ": " << layout(p.qBigEndian, p.qRecordMarkers)
              << (p.qTrailingBytes ? ", " + std::to_string(p.qTrailingBytes) + " trailing bytes ignored" : "") << "\n";
  for (size_t i = 0; i < p.grids.size(); ++i) {
    const Plot3dGridInfo& g = p.grids[i];
    std::cout << "  grid " << i + 1 << ": " << g.dims[0] << " x " << g.dims[1] << " x " << g.dims[2] << " points, "
              << g.cells << " cells";
    if (p.iblank) std::cout << " (" << g.blankedCells << " with a blanked point, dropped)";
    if (p.hasQ) std::cout << "; fsmach " << g.fsmach << ", alpha " << g.alpha << ", re " << g.re << ", time " << g.time;
    std::cout << "\n";
  }
  if (p.hasQ)
    std::cout << "  derived fields (VTK's, gamma 1.4, R 1): Pressure, Temperature, Velocity, VelocityMagnitude\n";
}

}  // namespace

void addInfo(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "Describe a mesh");
  auto mesh = std::make_shared<std::string>();
  auto field = std::make_shared<std::string>();
  auto q = std::make_shared<std::string>();
  cmd->add_option("mesh", *mesh, "Mesh file (.vtk, .vtu, .pvtu, .off, or a PLOT3D grid: .xyz, .x, .g, .bin, .p3d)")->required();
  cmd->add_option("--field", *field, "Field to use for the tetrahedral summary");
  cmd->add_option("--q", *q, "PLOT3D solution file for a PLOT3D grid given as the mesh");
  cmd->callback([mesh, field, q] {
    UnstructuredGrid g;
    if (!q->empty() || isPlot3dPath(*mesh)) {
      Plot3dInfo p3;
      g = readPlot3d(*mesh, *q, {}, &p3);
      printPlot3d(p3, *q);
    } else {
      g = readMesh(*mesh);
    }
    std::cout << *mesh << "\n  points: " << g.pointCount() << "\n  cells: " << g.cellCount() << "\n  cell types:\n";
    std::map<int, size_t> types;
    for (auto t : g.types) ++types[t];
    for (auto [t, n] : types) std::cout << "    " << cellTypeName(t) << " (" << t << "): " << n << "\n";
    Bounds b;
    for (size_t i = 0; i < g.pointCount(); ++i) b.extend(g.point(i));
    std::cout << "  bounds: [" << b.lo.x << ", " << b.hi.x << "] x [" << b.lo.y << ", " << b.hi.y << "] x [" << b.lo.z
              << ", " << b.hi.z << "]\n";
    for (auto* set : {&g.pointData, &g.cellData})
      for (auto& a : *set) {
        double lo = 1e300, hi = -1e300;
        for (size_t t = 0; t < a.tuples(); ++t) {
          double v = 0;
          if (a.components == 1) v = a.values[t];
          else
            for (int c = 0; c < a.components; ++c) v += a.values[t * size_t(a.components) + size_t(c)] * a.values[t * size_t(a.components) + size_t(c)];
          if (a.components > 1) v = std::sqrt(v);
          lo = std::min(lo, v), hi = std::max(hi, v);
        }
        std::cout << "  " << (set == &g.pointData ? "point" : "cell") << " field '" << a.name << "' (" << a.components
                  << (a.components > 1 ? " components, magnitude" : " component") << "): [" << lo << ", " << hi << "]\n";
      }
    struct H {
      size_t operator()(const std::array<float, 3>& k) const {
        uint32_t u[3];
        std::memcpy(u, k.data(), 12);
        return u[0] * 73856093u ^ u[1] * 19349663u ^ u[2] * 83492791u;
      }
    };
    std::unordered_set<std::array<float, 3>, H> seen;
    size_t dup = 0;
    for (size_t i = 0; i < g.pointCount(); ++i) {
      auto p = g.point(i);
      std::array<float, 3> k{float(p.x) + 0.0f, float(p.y) + 0.0f, float(p.z) + 0.0f};
      if (!seen.insert(k).second) ++dup;
    }
    std::cout << "  coincident points: " << dup << "\n";
    TetrahedralizeReport rep;
    TetMesh m = tetrahedralize(g, TetrahedralizeOptions{*field, false}, &rep);
    std::cout << "  tetrahedra: " << rep.tets << ", native cells (hexahedra, voxels, wedges, pyramids): "
              << rep.nativeCells << " (zero-volume skipped: " << rep.zeroVolume << ", inverted re-oriented: "
              << rep.inverted << ", self-intersecting split into tetrahedra: " << rep.selfIntersecting
              << ", lower-dimensional cells skipped: " << rep.lowerDimensional << ")\n  rendered field: '" << rep.field << "' [" << m.scalarMin << ", " << m.scalarMax << "]"
              << (rep.fieldFromCells ? (rep.cellToPoint ? " (cell data averaged to points)" : " (cell data, constant per cell)") : "") << "\n";
  });
}

}  // namespace tetvr::cli
