// The fields of a PLOT3D solution: what the Q file holds and what VTK's
// vtkMultiBlockPLOT3DReader derives from it, with its names and formulas.
#pragma once
#include <cstdint>
#include <vector>

#include "tetvr/mesh.hpp"

namespace tetvr::mesh::plot3d {

struct QFields {
  explicit QFields(uint64_t points) : density(points), momentum(3 * points), energy(points) {}
  std::vector<double> density, momentum, energy;  // momentum: 3 per point (z 0 in 2D)
};

// Appends Density, Momentum, StagnationEnergy, Pressure, Temperature,
// Velocity and VelocityMagnitude to the grid's point data.
void addQFields(UnstructuredGrid& grid, QFields&& q, double gamma, double gasConstant);

}  // namespace tetvr::mesh::plot3d
