// A float64 reference integrator written for the tests, independent of the
// renderer: it builds each pixel's ray from the camera contract, clips it
// against every tetrahedron's face planes, and integrates the
// emission-absorption model with fine midpoint sub-steps.
#pragma once
#include <vector>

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

// Surfaces for the reference (issue 24), in the camera contract's terms:
// distances along each pixel's ray (from the eye, or from the camera plane
// for parallel views), written independently of tetvr/surfaces.hpp.
struct ReferenceSurfaces {
  std::vector<double> stop;   // height * width, row 0 at the top: the ray ends there (+inf: never); empty: none
  std::vector<double> color;  // height * width * 4 premultiplied, composited behind; empty: opaque black where stop is finite
  struct Fragment {
    int x, y;
    double distance;
    double rgba[4];  // premultiplied
  };
  std::vector<Fragment> fragments;  // composited in distance order with the volume around them
  double depthOutOpacity = 0;       // > 0: fill *depth with the distance where the opacity first reaches it
};
// The same integration with the rays stopped, the surfaces composited and,
// with `depth`, the depth out (bisection on the stop distance, each trial
// integrated afresh from the segment's start).
Image referenceRender(const TetMesh& mesh, const Camera& cam, const TransferFunction& tf, int width, int height,
                      const ReferenceSurfaces& surfaces, std::vector<double>* depth = nullptr);

}  // namespace tetvr::test
