// The surface rasteriser: triangles -> the opaque layer's nearest hit per
// pixel, or a fragment per covered pixel for semi-transparent surfaces.
//
// Coverage uses the volume's rays and its rules (render/scan_converter.hpp):
// corners projected once through the frame's ViewTransform and snapped to
// 1/65536 pixel, exact integer edge functions (128-bit), and a pixel centre
// on an edge decided by perturbing it by (+eps, +eps^2). That rule depends on
// the edge's line alone, not on which triangle asks, so two triangles that
// share an edge (or a fan that shares a corner) never both take a pixel and
// never both miss it. The depth is not interpolated: each covered pixel's
// distance is the exact intersection of its ray with the triangle's plane,
// in double, from the triangle's unsnapped eye coordinates.
//
// Determinism: the image is cut into bands of rows; a band's pixels are
// written by one thread, visiting its triangles in (surface, triangle)
// order, and fragments are concatenated in band order, so neither the
// opaque layer nor the fragments depend on the thread count.
#include <algorithm>
#include <atomic>
#include <cmath>

#include "render/int128.hpp"
#include "render/worker_pool.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/surface_mesh.hpp"
#include "view/view_transform.hpp"

namespace tetvr {
namespace {

using Int = render::Int128;
constexpr int kBandRows = 16;

// One triangle on the screen (a clipped triangle gives one or two).
struct ScreenTri {
  int64_t X[3], Y[3];
  int x0, x1, y0, y1;       // pixel bounds, inclusive, inside the image
  int sigma;                // orientation of the snapped triangle (+1 or -1)
  view::EyePoint e[3];      // the original triangle's corners (eye coordinates): its plane
  uint32_t surface, tri;    // which surface, which of its triangles
};

struct Setup {
  const view::ViewTransform* view;
  const std::vector<StyledSurface>* surfaces;
};

view::EyePoint lerp(const view::EyePoint& a, const view::EyePoint& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.d + t * (b.d - a.d)};
}

// The sign of the edge function a->b at pixel centre (px, py), perturbed by
// (+eps, +eps^2) so that it is never zero for a proper edge.
inline int edgeSign(Int E, Int dx, Int dy) {
  if (E != 0) return E > 0 ? 1 : -1;
  if (dy != 0) return dy < 0 ? 1 : -1;
  return dx > 0 ? 1 : (dx < 0 ? -1 : 0);
}

void addScreenTri(const view::ViewTransform& v, const view::EyePoint c[3], const view::EyePoint orig[3], uint32_t surface,
                  uint32_t tri, std::vector<ScreenTri>& out) {
  ScreenTri s;
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (int k = 0; k < 3; ++k) {
    double u, w;
    v.toScreen(c[k], u, w);
    s.X[k] = view::ViewTransform::toFixed(u);
    s.Y[k] = view::ViewTransform::toFixed(w);
    s.e[k] = orig[k];
  }
  const Int area = Int(s.X[1] - s.X[0]) * Int(s.Y[2] - s.Y[0]) - Int(s.Y[1] - s.Y[0]) * Int(s.X[2] - s.X[0]);
  if (area == 0) return;  // seen edge-on after snapping: covers no pixel centre
  s.sigma = area > 0 ? 1 : -1;
  for (int k = 0; k < 3; ++k) {
    umin = std::min(umin, double(s.X[k])), umax = std::max(umax, double(s.X[k]));
    vmin = std::min(vmin, double(s.Y[k])), vmax = std::max(vmax, double(s.Y[k]));
  }
  const double one = view::kFixedOne;
  s.x0 = int(std::max(0.0, std::floor(umin / one)));
  s.x1 = int(std::min(double(v.width() - 1), std::ceil(umax / one)));
  s.y0 = int(std::max(0.0, std::floor(vmin / one)));
  s.y1 = int(std::min(double(v.height() - 1), std::ceil(vmax / one)));
  if (s.x0 > s.x1 || s.y0 > s.y1) return;
  s.surface = surface, s.tri = tri;
  out.push_back(s);
}

// A triangle's screen triangles: clipped at the near plane (the rays start
// there), the clipped corners computed from each edge's endpoints in point
// order so that two triangles sharing the edge cut it at the same point.
void setupTriangle(const view::ViewTransform& v, const SurfaceMesh& m, uint32_t surface, uint32_t t,
                   std::vector<ScreenTri>& out) {
  const uint32_t* id = &m.triangles[3 * size_t(t)];
  view::EyePoint e[3];
  int behind = 0;
  const double near = v.nearDepth();
  for (int k = 0; k < 3; ++k) {
    const Vec3 p = m.point(id[k]);
    e[k] = v.toEye(p.x, p.y, p.z);
    behind += e[k].d < near;
  }
  if (behind == 3) return;
  if (behind == 0) {
    addScreenTri(v, e, e, surface, t, out);
    return;
  }
  // Sutherland-Hodgman against d >= near: a triangle or a quadrilateral.
  view::EyePoint poly[4];
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const int j = (k + 1) % 3;
    const bool inK = e[k].d >= near, inJ = e[j].d >= near;
    if (inK) poly[n++] = e[k];
    if (inK != inJ) {
      int a = k, b = j;
      if (id[a] > id[b]) std::swap(a, b);
      const double s = (near - e[a].d) / (e[b].d - e[a].d);
      view::EyePoint c = lerp(e[a], e[b], s);
      c.d = near;
      poly[n++] = c;
    }
  }
  const view::EyePoint t0[3] = {poly[0], poly[1], poly[2]};
  addScreenTri(v, t0, e, surface, t, out);
  if (n == 4) {
    const view::EyePoint t1[3] = {poly[0], poly[2], poly[3]};
    addScreenTri(v, t1, e, surface, t, out);
  }
}

struct Shading {
  float r, g, b, a;  // premultiplied
};

// Everything a band needs to draw.
struct Target {
  const view::ViewTransform* view;
  const std::vector<StyledSurface>* surfaces;
  std::vector<double>* nearest;  // opaque: best distance so far per pixel
  OpaqueLayer* opaque;
};

// The exact distance along pixel (i, j)'s ray to the plane of `s`, and the
// hit point in eye coordinates; false if the ray is parallel to the plane.
bool rayHit(const view::ViewTransform& v, const ScreenTri& s, int i, int j, double& distance, view::EyePoint& hit) {
  const view::EyePoint &p0 = s.e[0], &p1 = s.e[1], &p2 = s.e[2];
  const double ax = p1.x - p0.x, ay = p1.y - p0.y, ad = p1.d - p0.d;
  const double bx = p2.x - p0.x, by = p2.y - p0.y, bd = p2.d - p0.d;
  const double nx = ay * bd - ad * by, ny = ad * bx - ax * bd, nd = ax * by - ay * bx;
  const double a = v.rayA(i), b = v.rayB(j);
  if (v.parallel()) {
    // Origin (a, b, 0), direction (0, 0, 1).
    if (nd == 0) return false;
    const double t = (nx * (p0.x - a) + ny * (p0.y - b) + nd * p0.d) / nd;
    distance = t;
    hit = {a, b, t};
  } else {
    // Origin the eye, direction (a, b, 1) per unit depth.
    const double den = nx * a + ny * b + nd;
    if (den == 0) return false;
    const double t = (nx * p0.x + ny * p0.y + nd * p0.d) / den;
    distance = t * std::sqrt(1.0 + a * a + b * b);
    hit = {t * a, t * b, t};
  }
  return std::isfinite(distance);
}

// Headlight shading at a hit: Lambert with the light at the eye, two-sided.
Shading shade(const view::ViewTransform& v, const StyledSurface& surf, const ScreenTri& s, const view::EyePoint& hit,
              int i, int j) {
  const view::EyePoint &p0 = s.e[0], &p1 = s.e[1], &p2 = s.e[2];
  Vec3 n = cross(Vec3(p1.x - p0.x, p1.y - p0.y, p1.d - p0.d), Vec3(p2.x - p0.x, p2.y - p0.y, p2.d - p0.d));
  const SurfaceMesh& m = *surf.mesh;
  if (!m.normals.empty()) {
    // Point normals, interpolated by the hit's barycentric coordinates.
    const double nn = dot(n, n);
    const Vec3 h(hit.x, hit.y, hit.d);
    auto E = [](const view::EyePoint& p) { return Vec3(p.x, p.y, p.d); };
    const double l0 = dot(n, cross(E(p2) - E(p1), h - E(p1))) / nn, l1 = dot(n, cross(E(p0) - E(p2), h - E(p2))) / nn;
    const double l[3] = {l0, l1, 1.0 - l0 - l1};
    const uint32_t* id = &m.triangles[3 * size_t(s.tri)];
    Vec3 w;
    for (int k = 0; k < 3; ++k) {
      const float* q = &m.normals[3 * size_t(id[k])];
      w = w + l[k] * Vec3(q[0], q[1], q[2]);
    }
    // World direction -> eye coordinates (the view's rotation).
    const view::EyePoint o = v.toEye(v.eye().x, v.eye().y, v.eye().z);
    const view::EyePoint we = v.toEye(v.eye().x + w.x, v.eye().y + w.y, v.eye().z + w.z);
    const Vec3 we3(we.x - o.x, we.y - o.y, we.d - o.d);
    if (length(we3) > 0) n = we3;
  }
  const Vec3 ray = v.parallel() ? Vec3(0, 0, 1) : Vec3(v.rayA(i), v.rayB(j), 1.0);
  const double ln = length(n) * length(ray);
  const double c = ln > 0 ? std::abs(dot(n, ray)) / ln : 0.0;
  const SurfaceStyle& st = surf.style;
  const float k = std::min(1.0f, st.ambient + st.diffuse * float(c));
  const float a = st.opacity;
  return {st.color[0] * k * a, st.color[1] * k * a, st.color[2] * k * a, a};
}

void drawBand(const Target& T, const std::vector<ScreenTri>& tris, const std::vector<uint32_t>& list, int band,
              std::vector<SurfaceFragment>& fragments) {
  const view::ViewTransform& v = *T.view;
  const int W = v.width();
  const int yb0 = band * kBandRows, yb1 = std::min(v.height() - 1, yb0 + kBandRows - 1);
  const Int one = Int(1) << view::kFixedShift;
  for (uint32_t ti : list) {
    const ScreenTri& s = tris[ti];
    const StyledSurface& surf = (*T.surfaces)[s.surface];
    const bool opaque = surf.style.opacity >= 1.0f;
    Int dx[3], dy[3];
    for (int k = 0; k < 3; ++k) {
      const int j = (k + 1) % 3;
      dx[k] = Int(s.X[j]) - Int(s.X[k]);
      dy[k] = Int(s.Y[j]) - Int(s.Y[k]);
    }
    const int y0 = std::max(s.y0, yb0), y1 = std::min(s.y1, yb1);
    for (int y = y0; y <= y1; ++y) {
      const Int py = Int(y) * one;
      Int E[3];
      const Int px0 = Int(s.x0) * one;
      for (int k = 0; k < 3; ++k) E[k] = dx[k] * (py - Int(s.Y[k])) - dy[k] * (px0 - Int(s.X[k]));
      for (int x = s.x0; x <= s.x1; ++x) {
        bool in = true;
        for (int k = 0; k < 3 && in; ++k) in = edgeSign(E[k], dx[k], dy[k]) * s.sigma > 0;
        if (in) {
          double dist;
          view::EyePoint hit;
          if (rayHit(v, s, x, y, dist, hit)) {
            dist = std::max(dist, 0.0);
            const size_t p = size_t(y) * size_t(W) + size_t(x);
            if (opaque) {
              if (dist < (*T.nearest)[p]) {
                (*T.nearest)[p] = dist;
                const Shading c = shade(v, surf, s, hit, x, y);
                float* o = &T.opaque->rgba[4 * p];
                o[0] = c.r, o[1] = c.g, o[2] = c.b, o[3] = 1.0f;
              }
            } else {
              const Shading c = shade(v, surf, s, hit, x, y);
              fragments.push_back({packPixel(uint32_t(x), uint32_t(y)), float(dist), c.r, c.g, c.b, c.a});
            }
          }
        }
        for (int k = 0; k < 3; ++k) E[k] -= dy[k] * one;
      }
    }
  }
}

}  // namespace

FrameGeometry rasterizeSurfaces(const std::vector<StyledSurface>& surfaces, const Camera& camera, int width, int height,
                                int threads) {
  if (width < 1 || height < 1 || width > 32768 || height > 32768)
    throw InputError("surfaces: image size must lie in [1, 32768] each side");
  camera.validate("camera");
  Bounds scene;
  bool anyOpaque = false;
  for (size_t i = 0; i < surfaces.size(); ++i) {
    const SurfaceStyle& st = surfaces[i].style;
    const std::string what = "surface " + std::to_string(i) + " (" + surfaces[i].mesh->source + ")";
    if (!(st.opacity > 0 && st.opacity <= 1)) throw InputError(what + ": opacity must lie in (0, 1]");
    for (float c : st.color)
      if (!(c >= 0 && c <= 1)) throw InputError(what + ": colour components must lie in [0, 1]");
    if (!(st.ambient >= 0 && st.diffuse >= 0 && std::isfinite(st.ambient + st.diffuse)))
      throw InputError(what + ": ambient and diffuse must be non-negative");
    surfaces[i].mesh->validate();
    scene.extend(surfaces[i].mesh->bounds());
    anyOpaque = anyOpaque || st.opacity >= 1.0f;
  }
  FrameGeometry g;
  if (anyOpaque) {
    g.opaque = OpaqueLayer(width, height);
    g.opaque.rgba.assign(size_t(width) * size_t(height) * 4, 0.0f);
  }
  if (scene.empty()) return g;
  const view::ViewTransform v(camera, width, height, scene);
  const int T = std::max(1, threads > 0 ? threads : defaultThreadCount());
  // 1. Set-up, in (surface, triangle) order (chunks in parallel, joined in order).
  std::vector<std::pair<uint32_t, uint32_t>> chunks;  // surface, first triangle
  constexpr uint32_t kChunk = 4096;
  for (size_t i = 0; i < surfaces.size(); ++i)
    for (size_t t = 0; t < surfaces[i].mesh->triangleCount(); t += kChunk) chunks.emplace_back(uint32_t(i), uint32_t(t));
  std::vector<std::vector<ScreenTri>> made(chunks.size());
  std::atomic<size_t> next{0};
  render::WorkerPool pool(T);
  pool.run([&](int) {
    for (size_t c; (c = next.fetch_add(1)) < chunks.size();) {
      const SurfaceMesh& m = *surfaces[chunks[c].first].mesh;
      const uint32_t end = uint32_t(std::min<size_t>(m.triangleCount(), size_t(chunks[c].second) + kChunk));
      for (uint32_t t = chunks[c].second; t < end; ++t) setupTriangle(v, m, chunks[c].first, t, made[c]);
    }
  });
  std::vector<ScreenTri> tris;
  for (auto& m : made) tris.insert(tris.end(), m.begin(), m.end());
  made.clear();
  // 2. Bands of rows, each with its triangles in order.
  const int bands = (height + kBandRows - 1) / kBandRows;
  std::vector<std::vector<uint32_t>> lists(static_cast<size_t>(bands));
  for (size_t i = 0; i < tris.size(); ++i)
    for (int b = tris[i].y0 / kBandRows; b <= tris[i].y1 / kBandRows; ++b) lists[size_t(b)].push_back(uint32_t(i));
  std::vector<double> nearest;
  if (anyOpaque) nearest.assign(size_t(width) * size_t(height), std::numeric_limits<double>::infinity());
  const Target target{&v, &surfaces, &nearest, &g.opaque};
  std::vector<std::vector<SurfaceFragment>> frags(static_cast<size_t>(bands));
  next = 0;
  pool.run([&](int) {
    for (size_t b; (b = next.fetch_add(1)) < size_t(bands);) drawBand(target, tris, lists[b], int(b), frags[b]);
  });
  if (anyOpaque)
    for (size_t p = 0; p < nearest.size(); ++p) g.opaque.distance[p] = float(nearest[p]);
  for (auto& f : frags) g.fragments.insert(g.fragments.end(), f.begin(), f.end());
  return g;
}

}  // namespace tetvr
