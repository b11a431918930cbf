// Geometry composited with the volume (issue 24): opaque surfaces given as a
// per-pixel distance and colour (another renderer's z-buffer, or surfaces
// tetvr rasterised itself), semi-transparent surface samples that join the
// merge as zero-length segments, and the depth the volume itself reaches.
//
// Distances are along each pixel's ray: from the eye for perspective views,
// from the camera plane for parallel ones (see camera.hpp for the rays).
//
//   tetvr::FrameGeometry g;
//   g.opaque = tetvr::OpaqueLayer(w, h);        // +inf everywhere: no surface
//   g.opaque.distance[y * w + x] = 3.5f;        // a surface at 3.5 along the ray
//   tetvr::Image img = renderer.render(camera, tf, g);
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

#include "tetvr/camera.hpp"

namespace tetvr {

// Opaque geometry: each pixel's ray stops at `distance`; the volume in front
// is composited over `rgba` there.
struct OpaqueLayer {
  int width = 0, height = 0;
  std::vector<float> distance;  // height * width, row 0 at the top; +inf: no surface on that ray
  std::vector<float> rgba;      // height * width * 4, premultiplied; empty: opaque black where distance is finite
  OpaqueLayer() = default;
  OpaqueLayer(int w, int h)
      : width(w), height(h), distance(size_t(w) * size_t(h), std::numeric_limits<float>::infinity()) {}
  bool empty() const { return distance.empty(); }
};

// One semi-transparent surface's sample on one pixel's ray: a zero-length
// segment at `distance`, ordered exactly with the volume's segments.
struct SurfaceFragment {
  uint32_t pixel;     // packPixel(x, y)
  float distance;     // along the ray, as above
  float r, g, b, a;   // premultiplied
};

// What a frame composites with its volume. Under MPI each rank passes its
// own (its surfaces, or none): the frame takes the nearest opaque surface of
// every pixel over the ranks, and every rank's fragments.
struct FrameGeometry {
  OpaqueLayer opaque;                      // empty: no opaque geometry
  std::vector<SurfaceFragment> fragments;  // any order, any number per pixel
  // > 0: the frame also returns Image::depth, the distance at which each
  // pixel's accumulated opacity first reaches this value (+inf: never).
  // Under MPI the largest any rank passes; the depth is on rank 0 with the
  // image (docs/rendering_model.md, "Surfaces and depth").
  double depthOutOpacity = 0;
};

// A VTK/OpenGL window z-buffer (values in [0, 1], row 0 at the bottom, as
// vtkRenderWindow::GetZbufferData returns it) with the camera's clipping
// range, as distances along the rays of `camera` (row 0 at the top); 1
// (the far plane, nothing drawn) becomes +inf.
OpaqueLayer opaqueFromZBuffer(const float* zbuffer, int width, int height, const Camera& camera, double near,
                              double far);

}  // namespace tetvr
