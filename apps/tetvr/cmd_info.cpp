// tetvr info MESH: counts, cell types, fields with ranges, bounds, degenerate
// and inverted cells, coincident points.
#include <cmath>
#include <cstring>
#include <iostream>
#include <unordered_set>

#include "commands.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr::cli {

void addInfo(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "Describe a mesh");
  auto mesh = std::make_shared<std::string>();
  auto field = std::make_shared<std::string>();
  cmd->add_option("mesh", *mesh, "Mesh file (.vtk, .vtu, .pvtu, .off)")->required();
  cmd->add_option("--field", *field, "Field to use for the tetrahedral summary");
  cmd->callback([mesh, field] {
    UnstructuredGrid g = readMesh(*mesh);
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
    std::cout << "  tetrahedra: " << rep.tets << " (zero-volume skipped: " << rep.zeroVolume
              << ", inverted re-oriented: " << rep.inverted << ", lower-dimensional cells skipped: " << rep.lowerDimensional
              << ")\n  rendered field: '" << rep.field << "' [" << m.scalarMin << ", " << m.scalarMax << "]"
              << (rep.fieldFromCells ? (rep.cellToPoint ? " (cell data averaged to points)" : " (cell data, constant per cell)") : "") << "\n";
  });
}

}  // namespace tetvr::cli
