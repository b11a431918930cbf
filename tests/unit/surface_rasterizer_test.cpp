// The surface rasteriser against independent references: each pixel's ray
// built here from the camera's definition (camera.hpp) and intersected in
// double with the exact plane or with every triangle (Moller-Trumbore), and
// watertightness on closed surfaces and on grids whose shared edges and
// corners fall exactly on pixel centres.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "tetvr/surface_mesh.hpp"

using namespace tetvr;

namespace {

// The ray of pixel (i, j) as camera.hpp defines it: origin and unit direction.
struct Ray {
  Vec3 o, d;
};
Ray pixelRay(const Camera& c, int W, int H, int i, int j) {
  const Vec3 f = normalize(c.focalPoint - c.position);
  const Vec3 r = normalize(cross(f, c.viewUp));
  const Vec3 u = cross(r, f);
  const double nx = 2.0 * (i + 0.5) / W - 1.0, ny = 1.0 - 2.0 * (j + 0.5) / H;
  const double aspect = double(W) / H;
  if (c.parallel) {
    const double h = c.parallelScale;
    return {c.position + (nx * h * aspect) * r + (ny * h) * u, f};
  }
  const double t = std::tan(c.viewAngle * M_PI / 360.0);
  return {c.position, normalize(f + (nx * t * aspect) * r + (ny * t) * u)};
}

// Moller-Trumbore in double: the distance along the unit ray, or -1.
double hitTriangle(const Ray& ray, Vec3 a, Vec3 b, Vec3 c, double* minBary = nullptr) {
  const Vec3 e1 = b - a, e2 = c - a, p = cross(ray.d, e2);
  const double det = dot(e1, p);
  if (std::abs(det) < 1e-300) return -1;
  const Vec3 s = ray.o - a;
  const double u = dot(s, p) / det;
  const Vec3 q = cross(s, e1);
  const double v = dot(ray.d, q) / det;
  const double t = dot(e2, q) / det;
  if (u < 0 || v < 0 || u + v > 1 || t < 0) return -1;
  if (minBary) *minBary = std::min({u, v, 1 - u - v});
  return t;
}

// A square [x0, x1] x [y0, y1] at height z as an n x n grid of jittered
// points, two triangles per cell.
SurfaceMesh tessellatedPlane(double x0, double x1, double y0, double y1, double z, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  SurfaceMesh s;
  s.source = "plane";
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double fx = i, fy = j;
      if (i > 0 && i < n) fx += jitter(rng);
      if (j > 0 && j < n) fy += jitter(rng);
      s.points.insert(s.points.end(), {float(x0 + (x1 - x0) * fx / n), float(y0 + (y1 - y0) * fy / n), float(z)});
    }
  auto id = [&](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s.triangles.insert(s.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      s.triangles.insert(s.triangles.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return s;
}

// An icosphere: the icosahedron subdivided `levels` times, projected on the sphere.
SurfaceMesh icosphere(Vec3 centre, double radius, int levels) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<uint32_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                            {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                            {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                            {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& q : p) q = normalize(q);
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto m = [&](uint32_t a, uint32_t b) {
      auto k = std::minmax(a, b);
      auto it = mid.find(k);
      if (it != mid.end()) return it->second;
      p.push_back(normalize(0.5 * (p[a] + p[b])));
      return mid[k] = uint32_t(p.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> g;
    for (auto& q : f) {
      uint32_t a = m(q[0], q[1]), b = m(q[1], q[2]), c = m(q[2], q[0]);
      g.push_back({q[0], a, c});
      g.push_back({q[1], b, a});
      g.push_back({q[2], c, b});
      g.push_back({a, b, c});
    }
    f = g;
  }
  SurfaceMesh s;
  s.source = "icosphere";
  for (auto& q : p) {
    Vec3 w = centre + radius * q;
    s.points.insert(s.points.end(), {float(w.x), float(w.y), float(w.z)});
  }
  for (auto& q : f) s.triangles.insert(s.triangles.end(), {q[0], q[1], q[2]});
  return s;
}

Camera perspectiveCamera() {
  Camera c;
  c.position = {0.7, -2.6, 1.9};
  c.focalPoint = {0.05, 0.02, -0.1};
  c.viewUp = {0, 0, 1};
  c.viewAngle = 35;
  return c;
}

}  // namespace

// A tessellated plane's depth is the ray's exact intersection with the
// plane (float storage: 1e-6 relative), and every pixel whose ray meets the
// square well inside is covered, every one that misses it well outside not.
TEST(SurfaceRasterizer, PlaneDepthIsTheExactRayPlaneDistance) {
  for (bool parallel : {false, true}) {
    Camera cam = perspectiveCamera();
    cam.parallel = parallel;
    cam.parallelScale = 0.9;
    const int W = 97, H = 64;
    const SurfaceMesh plane = tessellatedPlane(-0.8, 0.9, -0.7, 0.6, 0.15, 9, 7);
    const FrameGeometry g = rasterizeSurfaces({{&plane, {}}}, cam, W, H, 2);
    ASSERT_EQ(g.opaque.width, W);
    ASSERT_TRUE(g.fragments.empty());
    int checked = 0, covered = 0;
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        const Ray r = pixelRay(cam, W, H, i, j);
        const double t = (0.15 - r.o.z) / r.d.z;
        const Vec3 hit = r.o + t * r.d;
        const double inside = std::min({hit.x + 0.8, 0.9 - hit.x, hit.y + 0.7, 0.6 - hit.y});
        const float got = g.opaque.distance[size_t(j) * W + size_t(i)];
        if (inside > 1e-3) {
          ASSERT_TRUE(std::isfinite(got)) << "pixel " << i << "," << j << " missed (parallel " << parallel << ")";
          EXPECT_NEAR(got, t, 1e-6 * t) << "pixel " << i << "," << j;
          ++covered;
        } else if (inside < -1e-3) {
          EXPECT_TRUE(std::isinf(got)) << "pixel " << i << "," << j << " covered outside the square";
        }
        ++checked;
      }
    EXPECT_GT(covered, checked / 8);
  }
}

// An icosphere's nearest hit per pixel against every triangle intersected
// independently in double (pixels whose hit lies within 1e-4 of a triangle's
// edge are left to the watertightness tests: the corners are snapped).
TEST(SurfaceRasterizer, IcosphereDepthMatchesExactRayTriangleHits) {
  const SurfaceMesh ball = icosphere({0.1, -0.05, 0.0}, 0.7, 3);
  for (bool parallel : {false, true}) {
    Camera cam = perspectiveCamera();
    cam.parallel = parallel;
    const int W = 80, H = 72;
    const FrameGeometry g = rasterizeSurfaces({{&ball, {}}}, cam, W, H, 1);
    int compared = 0;
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        const Ray r = pixelRay(cam, W, H, i, j);
        double best = -1, bary = 0;
        for (size_t t = 0; t < ball.triangleCount(); ++t) {
          double b;
          const double d = hitTriangle(r, ball.point(ball.triangles[3 * t]), ball.point(ball.triangles[3 * t + 1]),
                                       ball.point(ball.triangles[3 * t + 2]), &b);
          if (d >= 0 && (best < 0 || d < best)) best = d, bary = b;
        }
        const float got = g.opaque.distance[size_t(j) * W + size_t(i)];
        if (best >= 0 && bary > 1e-4) {
          ASSERT_TRUE(std::isfinite(got)) << "pixel " << i << "," << j;
          EXPECT_NEAR(got, best, 2e-6 * best) << "pixel " << i << "," << j << " parallel " << parallel;
          ++compared;
        } else if (best < 0) {
          // A miss far from the silhouette stays empty.
          const Vec3 toC = Vec3(0.1, -0.05, 0.0) - r.o;
          const double off = length(toC - dot(toC, r.d) * r.d);
          if (off > 0.72) {
            EXPECT_TRUE(std::isinf(got)) << "pixel " << i << "," << j;
          }
        }
      }
    EXPECT_GT(compared, 1000);
  }
}

// A closed surface seen through: every covered ray enters and leaves it, so
// it has exactly two fragments (an edge counted twice or missed leaves
// one or three). Jittered views put pixel centres on edges at random.
TEST(SurfaceRasterizer, ClosedSurfaceIsHitTwicePerRay) {
  const SurfaceMesh ball = icosphere({0, 0, 0}, 0.8, 4);
  SurfaceStyle glass;
  glass.opacity = 0.5f;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int view = 0; view < 4; ++view) {
    Camera cam;
    cam.position = normalize(Vec3(u(rng), u(rng), u(rng))) * 3.0;
    cam.focalPoint = {0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng)};
    cam.viewUp = {0, 0, 1};
    cam.parallel = view % 2;
    const int W = 120, H = 90;
    const FrameGeometry g = rasterizeSurfaces({{&ball, glass}}, cam, W, H, 3);
    EXPECT_TRUE(g.opaque.empty());
    std::vector<int> count(size_t(W) * H, 0);
    for (const auto& f : g.fragments) {
      ++count[pixelY(f.pixel) * size_t(W) + pixelX(f.pixel)];
      EXPECT_FLOAT_EQ(f.a, 0.5f);
    }
    int covered = 0;
    for (int c : count) {
      EXPECT_TRUE(c == 0 || c == 2) << c << " hits on one ray (view " << view << ")";
      covered += c > 0;
    }
    EXPECT_GT(covered, W * H / 8);
  }
}

// A grid of squares whose corners lie exactly on pixel centres (an
// orthographic view along -z): every shared edge and corner is on a pixel
// centre, and the tie rule gives each of the N x N pixels of the
// half-open square exactly one triangle.
TEST(SurfaceRasterizer, SplitQuadsOnPixelCentresCoverEachPixelOnce) {
  const int N = 24, W = 40, H = 40;
  Camera cam;
  cam.parallel = true;
  cam.parallelScale = H / 2.0;  // one world unit per pixel
  cam.position = {W / 2.0 - 0.5, -(H / 2.0 - 0.5), 10};  // pixel (i, j) centre at world (i, -j)
  cam.focalPoint = {W / 2.0 - 0.5, -(H / 2.0 - 0.5), 0};
  cam.viewUp = {0, 1, 0};
  SurfaceMesh grid;
  grid.source = "grid";
  const int x0 = 5, y0 = 7, cell = 4, n = N / cell;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) grid.points.insert(grid.points.end(), {float(x0 + cell * i), float(-(y0 + cell * j)), 0.0f});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n) + 2, d = a + uint32_t(n) + 1;
      // Alternating diagonals: corners shared by 4, 6 or 8 triangles.
      if ((i + j) % 2) grid.triangles.insert(grid.triangles.end(), {a, b, c, a, c, d});
      else grid.triangles.insert(grid.triangles.end(), {a, b, d, b, c, d});
    }
  SurfaceStyle glass;
  glass.opacity = 0.25f;
  const FrameGeometry g = rasterizeSurfaces({{&grid, glass}}, cam, W, H, 2);
  std::vector<int> count(size_t(W) * H, 0);
  for (const auto& f : g.fragments) {
    ++count[pixelY(f.pixel) * size_t(W) + pixelX(f.pixel)];
    EXPECT_NEAR(f.distance, 10.0, 1e-5);
  }
  int covered = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int c = count[size_t(y) * W + size_t(x)];
      const bool inside = x >= x0 && x < x0 + N && y >= y0 && y < y0 + N;
      EXPECT_EQ(c, inside ? 1 : 0) << "pixel " << x << "," << y;
      covered += c;
    }
  EXPECT_EQ(covered, N * N);
}

// The nearest of two surfaces wins each pixel, whichever comes first, and
// shading follows the headlight: a face seen head-on is ambient + diffuse.
TEST(SurfaceRasterizer, NearestSurfaceWinsAndHeadlightShades) {
  Camera cam;
  cam.position = {0, 0, 5};
  cam.focalPoint = {0, 0, 0};
  cam.parallel = true;
  const SurfaceMesh nearPlane = tessellatedPlane(-0.5, 0.5, -0.5, 0.5, 1.0, 3, 1);
  const SurfaceMesh farPlane = tessellatedPlane(-2, 2, -2, 2, -1.0, 4, 2);
  SurfaceStyle red, blue;
  red.color = {1, 0, 0};
  blue.color = {0, 0, 1};
  for (int order = 0; order < 2; ++order) {
    std::vector<StyledSurface> list = {{&nearPlane, red}, {&farPlane, blue}};
    if (order) std::swap(list[0], list[1]);
    const int W = 32, H = 32;
    const FrameGeometry g = rasterizeSurfaces(list, cam, W, H, 1);
    const size_t centre = size_t(16) * W + 16, corner = size_t(1) * W + 1;
    EXPECT_NEAR(g.opaque.distance[centre], 4.0, 1e-6);
    EXPECT_NEAR(g.opaque.distance[corner], 6.0, 1e-6);
    EXPECT_NEAR(g.opaque.rgba[4 * centre], red.ambient + red.diffuse, 1e-6);
    EXPECT_EQ(g.opaque.rgba[4 * centre + 2], 0.0f);
    EXPECT_NEAR(g.opaque.rgba[4 * corner + 2], blue.ambient + blue.diffuse, 1e-6);
    EXPECT_EQ(g.opaque.rgba[4 * corner + 3], 1.0f);
  }
}

// The camera inside a surface's extent: triangles crossing the near plane
// are clipped, and what lies in front is still drawn at its exact depth.
TEST(SurfaceRasterizer, TrianglesThroughTheEyePlaneAreClipped) {
  Camera cam;
  cam.position = {0, -0.2, 0.3};
  cam.focalPoint = {0, 1, 0.3};
  cam.viewUp = {0, 0, 1};
  cam.viewAngle = 60;
  const SurfaceMesh floor = tessellatedPlane(-3, 3, -3, 3, 0.0, 6, 5);  // the eye above it, inside its extent
  const int W = 48, H = 48;
  const FrameGeometry g = rasterizeSurfaces({{&floor, {}}}, cam, W, H, 1);
  int covered = 0;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      const Ray r = pixelRay(cam, W, H, i, j);
      const float got = g.opaque.distance[size_t(j) * W + size_t(i)];
      if (r.d.z < -1e-3) {
        const double t = -r.o.z / r.d.z;
        const Vec3 hit = r.o + t * r.d;
        if (std::max(std::abs(hit.x), std::abs(hit.y)) < 2.99) {
          ASSERT_TRUE(std::isfinite(got)) << i << "," << j;
          EXPECT_NEAR(got, t, 1e-6 * t);
          ++covered;
        }
      } else if (r.d.z > 1e-3) {
        EXPECT_TRUE(std::isinf(got)) << "pixel " << i << "," << j << " looks up but hit the floor";
      }
    }
  EXPECT_GT(covered, W * H / 4);
}

TEST(SurfaceRasterizer, BadStyleIsAnInputError) {
  const SurfaceMesh plane = tessellatedPlane(0, 1, 0, 1, 0, 1, 1);
  SurfaceStyle s;
  s.opacity = 0;
  EXPECT_THROW(rasterizeSurfaces({{&plane, s}}, perspectiveCamera(), 8, 8), InputError);
  s.opacity = 1;
  s.color = {2, 0, 0};
  EXPECT_THROW(rasterizeSurfaces({{&plane, s}}, perspectiveCamera(), 8, 8), InputError);
  SurfaceMesh bad = plane;
  bad.triangles[0] = 99;
  EXPECT_THROW(rasterizeSurfaces({{&bad, {}}}, perspectiveCamera(), 8, 8), InputError);
}
