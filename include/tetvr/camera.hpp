// Camera with VTK's conventions, and the view presets.
//
// Pixel (i, j): column i from the left, row j from the top. Its ray passes
// through the pixel centre: ndc x = 2 (i + 0.5) / W - 1, ndc y = 1 - 2 (j + 0.5) / H.
// Perspective rays start at the camera position; orthographic rays start on
// the plane through the camera position, perpendicular to the view direction.
#pragma once
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "tetvr/vec3.hpp"

namespace tetvr {

struct Camera {
  Vec3 position{0, 0, 1};
  Vec3 focalPoint{0, 0, 0};
  Vec3 viewUp{0, 1, 0};
  bool parallel = false;
  double parallelScale = 1.0;  // half the view height in world units
  double viewAngle = 30.0;     // full vertical angle in degrees

  // Magnifies about the focal point by `factor`.
  void zoom(double factor);
  // Throws InputError (naming `source`) if degenerate.
  void validate(const std::string& source) const;
  nlohmann::json toJson() const;
};

Camera parseCamera(const std::string& text, const std::string& source);
Camera loadCamera(const std::string& path);

// "+x", "-x", "+y", "-y", "+z", "-z" or "iso": the camera on that side looking at
// the centre of `bounds`, up = +z (+y for the z views), fitting the bounding sphere.
Camera presetCamera(const std::string& name, const Bounds& bounds, bool parallel, double aspect = 1.0);
bool isViewPreset(const std::string& name);

}  // namespace tetvr
