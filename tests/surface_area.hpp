// A triangle surface's area, summed in double from its corners: the tests'
// own measure (the library has none), for boundaries and isosurfaces.
#pragma once
#include "tetvr/surface_mesh.hpp"

namespace tetvr::test {

inline double surfaceArea(const SurfaceMesh& s) {
  double a = 0;
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const uint32_t* v = &s.triangles[3 * t];
    a += 0.5 * length(cross(s.point(v[1]) - s.point(v[0]), s.point(v[2]) - s.point(v[0])));
  }
  return a;
}

}  // namespace tetvr::test
