// tetvr.Surface: the triangle surfaces tetvr draws itself (a mesh's boundary,
// an isosurface, a file, arrays), and the styled list a render rasterises
// (python/tetvr/_surfaces.py builds it: (Surface, (r, g, b), opacity,
// ambient, diffuse) per surface).
#pragma once
#include <nanobind/nanobind.h>

#include <vector>

#include "tetvr/surface_mesh.hpp"

namespace tetvr::py {

struct PySurface {
  SurfaceMesh mesh;
};

// geometry["surfaces"] as the rasteriser's list (pointing into the Python
// Surfaces, which the caller's arguments keep alive); empty if absent.
std::vector<StyledSurface> styledSurfacesOf(const nanobind::dict& geometry);

// Registers Surface, surface_color and tet_mesh on the module.
void bindSurfaces(nanobind::module_& m);

}  // namespace tetvr::py
