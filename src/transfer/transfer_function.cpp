#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "io/json_input.hpp"
#include "mesh/byte_reader.hpp"

#include "tetvr/transfer.hpp"
#include "tetvr/types.hpp"

namespace tetvr {
namespace {

template <size_t N>
std::array<double, N - 1> evalPiecewise(const std::vector<std::array<double, N>>& pts, double s) {
  std::array<double, N - 1> out{};
  if (pts.empty()) return out;
  if (s <= pts.front()[0]) {
    for (size_t i = 1; i < N; ++i) out[i - 1] = pts.front()[i];
    return out;
  }
  if (s >= pts.back()[0]) {
    for (size_t i = 1; i < N; ++i) out[i - 1] = pts.back()[i];
    return out;
  }
  auto it = std::upper_bound(pts.begin(), pts.end(), s, [](double v, const auto& p) { return v < p[0]; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  double t = b[0] > a[0] ? (s - a[0]) / (b[0] - a[0]) : 1.0;
  for (size_t i = 1; i < N; ++i) out[i - 1] = a[i] + t * (b[i] - a[i]);
  return out;
}

// The limit of the piecewise-linear function at s from below (or above): at
// a step (control points at the same s) the first (or last) of its points.
template <size_t N>
std::array<double, N - 1> limitPiecewise(const std::vector<std::array<double, N>>& pts, double s, bool below) {
  std::array<double, N - 1> out{};
  if (pts.empty()) return out;
  auto at = [&](size_t j) {
    for (size_t i = 1; i < N; ++i) out[i - 1] = pts[j][i];
    return out;
  };
  auto key = [](const auto& p, double v) { return p[0] < v; };
  if (below) {
    // The first point at or after s, interpolated from the one before it (strictly before s).
    auto it = std::lower_bound(pts.begin(), pts.end(), s, key);
    if (it == pts.end()) return at(pts.size() - 1);
    if (it == pts.begin() || (*it)[0] == s) return at(size_t(it - pts.begin()));  // exactly a point's value
    const auto& a = *(it - 1);
    const auto& b = *it;
    const double t = (s - a[0]) / (b[0] - a[0]);
    for (size_t i = 1; i < N; ++i) out[i - 1] = a[i] + t * (b[i] - a[i]);
    return out;
  }
  // The last point at or before s, interpolated towards the one after it (strictly after s).
  auto it = std::upper_bound(pts.begin(), pts.end(), s, [](double v, const auto& p) { return v < p[0]; });
  if (it == pts.begin()) return at(0);
  if (it == pts.end() || (*(it - 1))[0] == s) return at(size_t(it - pts.begin()) - 1);
  const auto& a = *(it - 1);
  const auto& b = *it;
  const double t = (s - a[0]) / (b[0] - a[0]);
  for (size_t i = 1; i < N; ++i) out[i - 1] = a[i] + t * (b[i] - a[i]);
  return out;
}

}  // namespace

std::array<double, 3> TransferFunction::color(double s) const { return evalPiecewise(colors, s); }
double TransferFunction::alpha(double s) const { return evalPiecewise(opacity, s)[0]; }
std::array<double, 3> TransferFunction::colorLimit(double s, bool below) const {
  return limitPiecewise(colors, s, below);
}
double TransferFunction::alphaLimit(double s, bool below) const { return limitPiecewise(opacity, s, below)[0]; }

double TransferFunction::rangeMin() const {
  double lo = 1e300;
  if (!colors.empty()) lo = std::min(lo, colors.front()[0]);
  if (!opacity.empty()) lo = std::min(lo, opacity.front()[0]);
  return lo;
}
double TransferFunction::rangeMax() const {
  double hi = -1e300;
  if (!colors.empty()) hi = std::max(hi, colors.back()[0]);
  if (!opacity.empty()) hi = std::max(hi, opacity.back()[0]);
  return hi;
}

void TransferFunction::rescale(double lo, double hi) {
  double a = rangeMin(), b = rangeMax();
  double k = b > a ? (hi - lo) / (b - a) : 0.0;
  for (auto& c : colors) c[0] = lo + (c[0] - a) * k;
  for (auto& o : opacity) o[0] = lo + (o[0] - a) * k;
}

nlohmann::json TransferFunction::toJson() const {
  nlohmann::json j;
  j["colors"] = colors;
  j["opacity"] = opacity;
  if (unitDistance > 0) j["unit_distance"] = unitDistance;  // unset (a ParaView preset): left out, chosen from the mesh
  j["background"] = background;
  return j;
}

TransferFunction parseTransferFunction(const std::string& text, const std::string& source) {
  auto fail = [&](const std::string& w) { throw InputError(source + ": " + w); };
  nlohmann::json j = io::parseJson(text, source);
  if (j.is_array()) {
    if (j.empty()) fail("empty preset list");
    j = j.front();  // a ParaView preset file is a list of presets: take the first
  }
  if (!j.is_object()) fail("expected a JSON object");
  TransferFunction tf;
  auto number = [&](const nlohmann::json& v, const std::string& what) {
    if (!v.is_number()) fail(what + " must be a number");
    double d = v.get<double>();
    if (!std::isfinite(d)) fail(what + " is not finite");
    return d;
  };
  // Scalar positions: the field is stored in float, so a position beyond
  // float range could never be met (and spans of 1e308 overflow).
  auto position = [&](const nlohmann::json& v, const std::string& what) {
    const double d = number(v, what);
    if (std::fabs(d) > 3.4028234663852886e38)
      {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", d);
      fail(what + " " + buf + " is beyond the float range of a field");
    }
    return d;
  };
  if (j.contains("colors")) {
    for (auto& p : j["colors"]) {
      if (!p.is_array() || p.size() != 4) fail("each entry of \"colors\" must be [s, r, g, b]");
      tf.colors.push_back({position(p[0], "colors s"), number(p[1], "r"), number(p[2], "g"), number(p[3], "b")});
    }
  } else if (j.contains("RGBPoints")) {
    auto& p = j["RGBPoints"];
    if (!p.is_array() || p.size() % 4 || p.empty()) fail("\"RGBPoints\" must hold 4 numbers per point");
    for (size_t i = 0; i < p.size(); i += 4)
      tf.colors.push_back({position(p[i], "RGBPoints"), number(p[i + 1], "RGBPoints"), number(p[i + 2], "RGBPoints"),
                           number(p[i + 3], "RGBPoints")});
    if (j.contains("ColorSpace") && j["ColorSpace"] != "RGB")
      std::cerr << "tetvr: note: " << source << ": colour space '" << j["ColorSpace"].get<std::string>()
                << "' is interpolated in RGB\n";
  }
  if (j.contains("opacity")) {
    for (auto& p : j["opacity"]) {
      if (!p.is_array() || p.size() != 2) fail("each entry of \"opacity\" must be [s, a]");
      tf.opacity.push_back({position(p[0], "opacity s"), number(p[1], "opacity a")});
    }
  } else if (j.contains("Points")) {
    auto& p = j["Points"];
    if (!p.is_array() || p.size() % 4 || p.empty()) fail("\"Points\" must hold 4 numbers per point (x, a, midpoint, sharpness)");
    bool warned = false;
    for (size_t i = 0; i < p.size(); i += 4) {
      tf.opacity.push_back({position(p[i], "Points"), number(p[i + 1], "Points")});
      if (!warned && (number(p[i + 2], "Points") != 0.5 || number(p[i + 3], "Points") != 0.0)) {
        std::cerr << "tetvr: note: " << source << ": opacity midpoint/sharpness are ignored (piecewise linear)\n";
        warned = true;
      }
    }
  }
  if (tf.colors.empty()) fail("no colour control points (\"colors\" or \"RGBPoints\")");
  if (tf.opacity.empty()) {
    // A colour-only preset: a ramp over its range, as ParaView would start with.
    tf.opacity = {{tf.colors.front()[0], 0.0}, {tf.colors.back()[0], 1.0}};
  }
  auto bySort = [](const auto& a, const auto& b) { return a[0] < b[0]; };
  std::stable_sort(tf.colors.begin(), tf.colors.end(), bySort);
  std::stable_sort(tf.opacity.begin(), tf.opacity.end(), bySort);
  for (auto& o : tf.opacity)
    if (o[1] < 0 || o[1] > 1) fail("opacity values must lie in [0, 1], found " + std::to_string(o[1]));
  for (auto& c : tf.colors)
    for (int k = 1; k < 4; ++k)
      if (c[size_t(k)] < 0 || c[size_t(k)] > 1) fail("colour components must lie in [0, 1]");
  if (j.contains("unit_distance")) {
    tf.unitDistance = number(j["unit_distance"], "unit_distance");
    if (!(tf.unitDistance > 0)) fail("unit_distance must be positive");
  } else {
    tf.unitDistance = -1;  // to be chosen from the mesh size
  }
  if (j.contains("background")) {
    auto& b = j["background"];
    if (!b.is_array() || b.size() != 3) fail("\"background\" must be [r, g, b]");
    for (size_t i = 0; i < 3; ++i) tf.background[i] = number(b[i], "background");
  }
  return tf;
}

TransferFunction loadTransferFunction(const std::string& path) {
  return parseTransferFunction(mesh::readFileBytes(path), path);
}

TransferFunction defaultTransferFunction(double lo, double hi, double diagonal) {
  // viridis (matplotlib), sampled at nine points.
  static const double v[9][3] = {{0.267004, 0.004874, 0.329415}, {0.282623, 0.140926, 0.457517},
                                 {0.229739, 0.322361, 0.545706}, {0.172719, 0.448791, 0.557885},
                                 {0.127568, 0.566949, 0.550556}, {0.157851, 0.683765, 0.501686},
                                 {0.369214, 0.788888, 0.382914}, {0.678489, 0.863742, 0.189503},
                                 {0.993248, 0.906157, 0.143936}};
  TransferFunction tf;
  if (!(hi > lo)) hi = lo + 1.0;
  for (int i = 0; i < 9; ++i) tf.colors.push_back({lo + (hi - lo) * i / 8.0, v[i][0], v[i][1], v[i][2]});
  tf.opacity = {{lo, 0.0}, {hi, 1.0}};
  tf.unitDistance = diagonal > 0 ? diagonal / 10.0 : 1.0;
  return tf;
}

}  // namespace tetvr
