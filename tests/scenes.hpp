// Cameras the tests share (no test framework here: the MPI checks use it too).
#pragma once
#include "tetvr/camera.hpp"

namespace tetvr::test {

// A perspective camera inside the mesh's box, looking at its centre: cells
// cross the near plane (the clipped path).
inline Camera insideCamera(const Bounds& b) {
  Camera c;
  c.position = Vec3(b.lo.x + 0.2 * (b.hi.x - b.lo.x), b.lo.y + 0.3 * (b.hi.y - b.lo.y), b.lo.z + 0.55 * (b.hi.z - b.lo.z));
  c.focalPoint = b.center();
  c.viewUp = Vec3(0, 0, 1);
  c.viewAngle = 60;
  return c;
}

}  // namespace tetvr::test
