// SurfaceMesh's checks and helpers, point normals and the named colours.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "tetvr/surface_mesh.hpp"

namespace tetvr {

Bounds SurfaceMesh::bounds() const {
  Bounds b;
  for (size_t i = 0; i < pointCount(); ++i) b.extend(point(i));
  return b;
}

void SurfaceMesh::validate() const {
  auto fail = [&](const std::string& w) { throw InputError(source + ": " + w); };
  if (points.size() % 3) fail("point coordinates are not a multiple of 3");
  if (triangles.size() % 3) fail("triangle indices are not a multiple of 3");
  const size_t np = pointCount();
  if (np > UINT32_MAX) fail("more than 2^32 points");
  for (size_t i = 0; i < points.size(); ++i)
    if (!std::isfinite(points[i])) fail("point " + std::to_string(i / 3) + " has a non-finite coordinate");
  for (size_t i = 0; i < triangles.size(); ++i)
    if (triangles[i] >= np)
      fail("triangle " + std::to_string(i / 3) + " uses point " + std::to_string(triangles[i]) + " of " +
           std::to_string(np));
  if (!scalars.empty() && scalars.size() != np) fail(std::to_string(scalars.size()) + " scalars for " + std::to_string(np) + " points");
  if (!normals.empty() && normals.size() != 3 * np)
    fail(std::to_string(normals.size() / 3) + " normals for " + std::to_string(np) + " points");
}

void SurfaceMesh::append(const SurfaceMesh& o) {
  const uint32_t base = uint32_t(pointCount());
  const bool keepScalars = (!scalars.empty() || pointCount() == 0) && !o.scalars.empty();
  const bool keepNormals = (!normals.empty() || pointCount() == 0) && !o.normals.empty();
  if (!keepScalars) scalars.clear();
  if (!keepNormals) normals.clear();
  points.insert(points.end(), o.points.begin(), o.points.end());
  for (uint32_t t : o.triangles) triangles.push_back(base + t);
  if (keepScalars) scalars.insert(scalars.end(), o.scalars.begin(), o.scalars.end());
  if (keepNormals) normals.insert(normals.end(), o.normals.begin(), o.normals.end());
}

void computePointNormals(SurfaceMesh& s) {
  std::vector<double> acc(3 * s.pointCount(), 0.0);
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const uint32_t* v = &s.triangles[3 * t];
    const Vec3 n = cross(s.point(v[1]) - s.point(v[0]), s.point(v[2]) - s.point(v[0]));  // |n| = 2 area
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) acc[3 * v[k] + size_t(j)] += n[j];
  }
  s.normals.assign(acc.size(), 0.0f);
  for (size_t i = 0; i < s.pointCount(); ++i) {
    const Vec3 n(acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]);
    const double l = length(n);
    if (l > 0)
      for (int j = 0; j < 3; ++j) s.normals[3 * i + size_t(j)] = float(n[j] / l);
  }
}

std::array<float, 3> parseSurfaceColor(const std::string& text, const std::string& what) {
  static const std::pair<const char*, std::array<float, 3>> kNames[] = {
      {"white", {1, 1, 1}},        {"gray", {0.6f, 0.6f, 0.6f}},   {"grey", {0.6f, 0.6f, 0.6f}},
      {"black", {0, 0, 0}},        {"red", {0.85f, 0.15f, 0.1f}},  {"green", {0.2f, 0.7f, 0.25f}},
      {"blue", {0.2f, 0.35f, 0.9f}}, {"yellow", {0.95f, 0.85f, 0.2f}}, {"orange", {0.95f, 0.55f, 0.1f}},
      {"cyan", {0.2f, 0.8f, 0.85f}}, {"magenta", {0.8f, 0.25f, 0.75f}}, {"steel", {0.7f, 0.74f, 0.8f}},
      {"bone", {0.89f, 0.85f, 0.79f}}};
  for (const auto& [name, rgb] : kNames)
    if (text == name) return rgb;
  if (text.size() == 7 && text[0] == '#') {
    unsigned r, g, b;
    char tail;
    if (std::sscanf(text.c_str() + 1, "%2x%2x%2x%c", &r, &g, &b, &tail) == 3 &&
        text.find_first_not_of("0123456789abcdefABCDEF", 1) == std::string::npos)
      return {float(r) / 255.0f, float(g) / 255.0f, float(b) / 255.0f};
  }
  std::string names;
  for (const auto& n : kNames) names += std::string(names.empty() ? "" : ", ") + n.first;
  throw InputError(what + ": unknown colour '" + text + "' (expected #rrggbb or one of " + names + ")");
}

}  // namespace tetvr
