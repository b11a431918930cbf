#include "surface/vtp_polys.hpp"

namespace tetvr::surface {

SurfaceMesh readVtpPolygons(const std::string& path) {
  const UnstructuredGrid g = mesh::readPolyDataGrid(path);
  SurfaceMesh s;
  s.source = path;
  s.points.reserve(g.points.size());
  for (double p : g.points) s.points.push_back(float(p));
  for (size_t c = 0; c < g.cellCount(); ++c) {
    const int64_t a = g.offsets[c], n = g.offsets[c + 1] - a;
    if (n < 3) continue;  // (a degenerate polygon: nothing to draw)
    // A fan from the polygon's first corner (VTK's polygons are convex or drawn so).
    for (int64_t k = 1; k + 1 < n; ++k)
      s.triangles.insert(s.triangles.end(), {uint32_t(g.connectivity[size_t(a)]), uint32_t(g.connectivity[size_t(a + k)]),
                                             uint32_t(g.connectivity[size_t(a + k + 1)])});
  }
  for (const DataArray& d : g.pointData)
    if (d.name == "Normals" && d.components == 3)
      for (double v : d.values) s.normals.push_back(float(v));
  return s;
}

}  // namespace tetvr::surface
