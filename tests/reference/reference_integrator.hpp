// A float64 reference integrator written for the tests, independent of the
// renderer: it builds each pixel's ray from the camera contract, clips it
// against every tetrahedron's face planes, and integrates the
// emission-absorption model with fine midpoint sub-steps.
#pragma once
#include "tetvr/camera.hpp"
#include "tetvr/image.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/transfer.hpp"

namespace tetvr::test {

struct Ray {
  Vec3 origin, dir;  // dir has unit length
};
// The ray of pixel (i, j) by the documented contract.
Ray pixelRay(const Camera& cam, int width, int height, int i, int j);

// Integrates c tau exp(-int tau) along a ray whose scalar goes linearly from s0
// to s1 over length L, composited under (C, T): C += T * ..., T *= transmittance.
void integrateSegment(const TransferFunction& tf, double s0, double s1, double L, double C[3], double& T, int minSteps = 8);

Image referenceRender(const TetMesh& mesh, const Camera& cam, const TransferFunction& tf, int width, int height);

}  // namespace tetvr::test
