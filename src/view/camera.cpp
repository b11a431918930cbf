#include "tetvr/camera.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <nlohmann/json.hpp>

#include "io/json_input.hpp"
#include "mesh/byte_reader.hpp"

#include "tetvr/types.hpp"

namespace tetvr {

void Camera::zoom(double f) {
  if (!(f > 0)) throw InputError("--zoom must be positive");
  if (parallel) parallelScale /= f;
  else viewAngle = 2.0 * std::atan(std::tan(viewAngle * M_PI / 360.0) / f) * 180.0 / M_PI;
}

// Coordinates beyond this are refused: the projection squares distances and
// takes cross products in double, which overflow near 1e154; 1e100 is far
// beyond any float32 mesh coordinate (3.4e38) and leaves that headroom.
constexpr double kMaxCameraCoordinate = 1e100;

namespace {
// |v| without overflow or underflow in the squares (v scaled by its largest component).
double safeLength(Vec3 v) {
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  return m > 0 ? m * length(Vec3(v.x / m, v.y / m, v.z / m)) : 0.0;
}
}  // namespace

void Camera::validate(const std::string& source) const {
  auto fail = [&](const std::string& w) { throw InputError(source + ": " + w); };
  const std::pair<const char*, Vec3> vectors[] = {{"position", position}, {"focal_point", focalPoint}, {"view_up", viewUp}};
  for (const auto& [name, v] : vectors)
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(v[i])) fail(std::string("\"") + name + "\" has a non-finite coordinate");
      if (std::abs(v[i]) > kMaxCameraCoordinate) {
        char value[32];
        std::snprintf(value, sizeof value, "%.3g", std::abs(v[i]));
        fail(std::string("\"") + name + "\" has a coordinate of magnitude " + value +
             ": camera coordinates must lie within +-1e100");
      }
    }
  const Vec3 d = focalPoint - position;
  const double dl = safeLength(d), ul = safeLength(viewUp);
  if (dl == 0) fail("camera position equals its focal point");
  if (ul == 0) fail("view_up must not be zero");
  if (safeLength(cross(Vec3(d.x / dl, d.y / dl, d.z / dl), Vec3(viewUp.x / ul, viewUp.y / ul, viewUp.z / ul))) <= 1e-12) fail("view_up is parallel to the view direction");
  if (parallel && !(parallelScale > 0 && std::isfinite(parallelScale))) fail("parallel_scale must be a positive number");
  if (!parallel && !(viewAngle > 0 && viewAngle < 180)) fail("view_angle must lie in (0, 180) degrees");
}

nlohmann::json Camera::toJson() const {
  auto v = [](Vec3 a) { return nlohmann::json::array({a.x, a.y, a.z}); };
  return {{"position", v(position)}, {"focal_point", v(focalPoint)}, {"view_up", v(viewUp)},
          {"parallel_projection", parallel}, {"parallel_scale", parallelScale}, {"view_angle", viewAngle}};
}

Camera parseCamera(const std::string& text, const std::string& source) {
  auto fail = [&](const std::string& w) { throw InputError(source + ": " + w); };
  nlohmann::json j = io::parseJson(text, source);
  if (!j.is_object()) fail("camera must be a JSON object");
  auto vec = [&](const char* key, Vec3 def, bool required) {
    if (!j.contains(key)) {
      if (required) fail(std::string("camera needs \"") + key + "\"");
      return def;
    }
    auto& a = j[key];
    if (!a.is_array() || a.size() != 3 || !a[0].is_number() || !a[1].is_number() || !a[2].is_number())
      fail(std::string("\"") + key + "\" must be [x, y, z]");
    return Vec3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  };
  Camera c;
  c.position = vec("position", c.position, true);
  c.focalPoint = vec("focal_point", c.focalPoint, true);
  c.viewUp = vec("view_up", c.viewUp, false);
  if (j.contains("parallel_projection")) {
    if (!j["parallel_projection"].is_boolean()) fail("\"parallel_projection\" must be true or false");
    c.parallel = j["parallel_projection"].get<bool>();
  }
  if (j.contains("parallel_scale")) {
    if (!j["parallel_scale"].is_number()) fail("\"parallel_scale\" must be a number");
    c.parallelScale = j["parallel_scale"].get<double>();
  }
  if (j.contains("view_angle")) {
    if (!j["view_angle"].is_number()) fail("\"view_angle\" must be a number");
    c.viewAngle = j["view_angle"].get<double>();
  }
  c.validate(source);
  return c;
}

Camera loadCamera(const std::string& path) { return parseCamera(mesh::readFileBytes(path), path); }

bool isViewPreset(const std::string& n) {
  return n == "+x" || n == "-x" || n == "+y" || n == "-y" || n == "+z" || n == "-z" || n == "iso";
}

Camera presetCamera(const std::string& name, const Bounds& b, bool parallel, double aspect) {
  Vec3 dir, up(0, 0, 1);
  if (name == "+x") dir = {1, 0, 0};
  else if (name == "-x") dir = {-1, 0, 0};
  else if (name == "+y") dir = {0, 1, 0};
  else if (name == "-y") dir = {0, -1, 0};
  else if (name == "+z") { dir = {0, 0, 1}; up = {0, 1, 0}; }
  else if (name == "-z") { dir = {0, 0, -1}; up = {0, 1, 0}; }
  else if (name == "iso") dir = normalize(Vec3(1, -1, 1));
  else throw InputError("unknown view '" + name + "' (expected +x, -x, +y, -y, +z, -z or iso)");
  Camera c;
  Vec3 centre = b.center();
  double radius = 0.5 * b.diagonal();
  if (!(radius > 0)) radius = 1.0;
  c.focalPoint = centre;
  c.viewUp = up;
  c.parallel = parallel;
  c.viewAngle = 30.0;
  // Fit the bounding sphere in the narrower of the two image directions.
  double fit = aspect < 1.0 ? 1.0 / aspect : 1.0;
  c.parallelScale = radius * fit;
  double half = std::atan(std::tan(c.viewAngle * M_PI / 360.0) / fit);
  double dist = radius / std::sin(half);
  c.position = centre + dist * dir;
  return c;
}

}  // namespace tetvr
