// VTK's derived PLOT3D functions (vtkMultiBlockPLOT3DReader's Compute*
// functors), written from their definitions: velocity v = m / rho, pressure
// p = (gamma - 1) (e - rho |v|^2 / 2), temperature p / (rho R). A density of
// exactly 0 is taken as 1 in the divisions, as VTK does, so that every
// derived value of finite input is finite.
#include "mesh/plot3d_fields.hpp"

#include <cmath>

namespace tetvr::mesh::plot3d {

void addQFields(UnstructuredGrid& grid, QFields&& q, double gamma, double gasConstant) {
  const size_t n = q.density.size();
  std::vector<double> pressure(n), temperature(n), velocity(3 * n), speed(n);
  for (size_t i = 0; i < n; ++i) {
    const double d = q.density[i] != 0.0 ? q.density[i] : 1.0;
    const double rr = 1.0 / d;
    const double u = q.momentum[3 * i] * rr, v = q.momentum[3 * i + 1] * rr, w = q.momentum[3 * i + 2] * rr;
    const double v2 = u * u + v * v + w * w;
    const double p = (gamma - 1.0) * (q.energy[i] - 0.5 * d * v2);
    pressure[i] = p;
    temperature[i] = p * rr / gasConstant;
    velocity[3 * i] = u, velocity[3 * i + 1] = v, velocity[3 * i + 2] = w;
    speed[i] = std::sqrt(v2);
  }
  auto& pd = grid.pointData;
  pd.push_back(DataArray{"Density", 1, std::move(q.density)});
  pd.push_back(DataArray{"Momentum", 3, std::move(q.momentum)});
  pd.push_back(DataArray{"StagnationEnergy", 1, std::move(q.energy)});
  pd.push_back(DataArray{"Pressure", 1, std::move(pressure)});
  pd.push_back(DataArray{"Temperature", 1, std::move(temperature)});
  pd.push_back(DataArray{"Velocity", 3, std::move(velocity)});
  pd.push_back(DataArray{"VelocityMagnitude", 1, std::move(speed)});
}

}  // namespace tetvr::mesh::plot3d
