// A .vtp (VTK XML PolyData) as a triangle surface: the project's VTK XML
// reader in its PolyData mode (mesh/vtu_reader.cpp) gives the <Polys> as
// polygon cells, with every encoding the .vtu reader knows.
#pragma once
#include <string>

#include "tetvr/mesh.hpp"
#include "tetvr/surface_mesh.hpp"

namespace tetvr::mesh {
// The <Polys> of every piece as VTK_POLYGON cells, the point and cell data as
// for a .vtu (defined in mesh/vtu_reader.cpp). Throws InputError naming the file.
UnstructuredGrid readPolyDataGrid(const std::string& path);
}  // namespace tetvr::mesh

namespace tetvr::surface {
// The polygons fanned into triangles; a 3-component point array named
// "Normals" (as ParaView writes it) becomes the shading normals.
SurfaceMesh readVtpPolygons(const std::string& path);
}  // namespace tetvr::surface
