// opaqueFromZBuffer (tetvr/surfaces.hpp): a VTK/OpenGL window z-buffer as
// distances along tetvr's rays.
//
// OpenGL maps eye depth d in [near, far] to window z in [0, 1]: for a
// perspective projection z = (1/near - 1/d) / (1/near - 1/far), so
// d = near far / (far - z (far - near)); for a parallel one z is linear,
// d = near + z (far - near). The distance along pixel (i, j)'s ray is d
// times the ray's length per unit depth (ViewTransform::rayLengthPerDepth:
// 1 for parallel views, whose rays start on the camera plane).
#include <cmath>
#include <limits>
#include <string>

#include "tetvr/surfaces.hpp"
#include "tetvr/types.hpp"
#include "view/view_transform.hpp"

namespace tetvr {

OpaqueLayer opaqueFromZBuffer(const float* zbuffer, int width, int height, const Camera& camera, double near,
                              double far) {
  if (width <= 0 || height <= 0 || !zbuffer)
    throw InputError("z-buffer: " + std::to_string(width) + " x " + std::to_string(height) + " pixels");
  if (!(std::isfinite(near) && std::isfinite(far) && far > near) || (!camera.parallel && !(near > 0)))
    throw InputError("z-buffer: clipping range (" + std::to_string(near) + ", " + std::to_string(far) +
                     "): expected near < far" + (camera.parallel ? "" : ", near > 0 for a perspective camera"));
  camera.validate("z-buffer camera");
  const view::ViewTransform view(camera, width, height, Bounds{});
  OpaqueLayer out(width, height);
  for (int row = 0; row < height; ++row) {
    const int j = height - 1 - row;  // OpenGL's row 0 is the bottom one
    for (int i = 0; i < width; ++i) {
      const float z = zbuffer[size_t(row) * size_t(width) + size_t(i)];
      if (!(z >= 0.0f && z <= 1.0f))
        throw InputError("z-buffer: value " + std::to_string(z) + " at (" + std::to_string(i) + ", " +
                         std::to_string(row) + "), expected in [0, 1]");
      if (z == 1.0f) continue;  // the far plane: nothing drawn
      const double zd = double(z);
      const double d = camera.parallel ? near + zd * (far - near) : near * far / (far - zd * (far - near));
      out.distance[size_t(j) * size_t(width) + size_t(i)] = float(d * view.rayLengthPerDepth(i, j));
    }
  }
  return out;
}

}  // namespace tetvr
