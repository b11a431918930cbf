// Surfaces and depth (issue 24) against independent references: the float64
// reference integrator with its rays stopped at analytic surfaces (a plane,
// a sphere) computed here from the camera contract, the surface colour
// behind, semi-transparent fragments, depth out; the cut image of a plane
// against the image of the mesh clipped exactly at that plane; native cells
// cut against the cell reference; the same bits over threads and ranks.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <mutex>

#include "cell_scenes.hpp"
#include "comm/local_transport.hpp"
#include "reference/cell_reference.hpp"
#include "reference/reference_integrator.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/surfaces.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

RenderOptions options(int W, int H, int threads = 1) {
  RenderOptions o;
  o.width = W, o.height = H, o.regions = 16, o.threads = threads;
  o.earlyTermination = 1.0;
  return o;
}

TransferFunction bumpyTf(double lo, double hi, double diag) {
  TransferFunction tf = defaultTransferFunction(lo, hi, diag);
  const double w = hi - lo;
  tf.opacity = {{lo, 0.05}, {lo + 0.3 * w, 0.25}, {lo + 0.45 * w, 0.8}, {lo + 0.55 * w, 0.2}, {hi, 0.6}};
  tf.unitDistance = diag / 4.0;
  return tf;
}

// Distances along the contract's rays (tests/reference) to analytic surfaces.
struct Plane {
  Vec3 n;
  double c;  // n . x = c
  double hit(const test::Ray& r) const {
    const double nd = dot(n, r.dir);
    if (nd == 0) return kInf;
    const double t = (c - dot(n, r.origin)) / nd;
    return t >= 0 ? t : kInf;
  }
};
struct Sphere {
  Vec3 centre;
  double radius;
  double hit(const test::Ray& r) const {
    const Vec3 o = r.origin - centre;
    const double b = dot(o, r.dir), cc = dot(o, o) - radius * radius, disc = b * b - cc;
    if (disc < 0) return kInf;
    const double t0 = -b - std::sqrt(disc), t1 = -b + std::sqrt(disc);
    return t0 >= 0 ? t0 : t1 >= 0 ? t1 : kInf;
  }
};

// The distance image of a surface, as float (what the renderer is given)
// and the same values in double for the reference.
template <class Surface>
void distances(const Surface& s, const Camera& cam, int W, int H, OpaqueLayer& layer, test::ReferenceSurfaces& ref) {
  layer = OpaqueLayer(W, H);
  ref.stop.assign(size_t(W) * size_t(H), kInf);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * size_t(W) + size_t(x);
      layer.distance[p] = float(s.hit(test::pixelRay(cam, W, H, x, y)));
      ref.stop[p] = double(layer.distance[p]);
    }
}

// A colour per pixel for the opaque surface (premultiplied, alpha < 1 on
// some pixels so the background shows through).
void colours(int W, int H, OpaqueLayer& layer, test::ReferenceSurfaces& ref) {
  layer.rgba.resize(size_t(W) * size_t(H) * 4);
  ref.color.resize(layer.rgba.size());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * size_t(W) + size_t(x);
      const float a = (x + y) % 3 == 0 ? 0.6f : 1.0f;
      const float c[4] = {a * float(x) / float(W), a * float(y) / float(H), a * 0.5f, a};
      for (int k = 0; k < 4; ++k) layer.rgba[p * 4 + size_t(k)] = c[k], ref.color[p * 4 + size_t(k)] = double(c[k]);
    }
}

// Semi-transparent fragments on a surface, one per pixel it covers.
template <class Surface>
void fragments(const Surface& s, const Camera& cam, int W, int H, float alpha, FrameGeometry& g,
               test::ReferenceSurfaces& ref) {
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double t = s.hit(test::pixelRay(cam, W, H, x, y));
      if (!std::isfinite(t)) continue;
      const float d = float(t), c[4] = {alpha * 0.9f, alpha * 0.8f, alpha * 0.1f, alpha};
      g.fragments.push_back({packPixel(uint32_t(x), uint32_t(y)), d, c[0], c[1], c[2], c[3]});
      ref.fragments.push_back({x, y, double(d), {double(c[0]), double(c[1]), double(c[2]), double(c[3])}});
    }
}

double coverage(const Image& img) {
  double n = 0;
  for (size_t i = 3; i < img.rgba.size(); i += 4) n += img.rgba[i] > 0.01;
  return n / double(img.width * img.height);
}

void compare(const std::string& name, const TetMesh& mesh, const Camera& cam, const TransferFunction& tf, int W, int H,
             const FrameGeometry& g, const test::ReferenceSurfaces& ref, double limit = 1e-5,
             FrameStats* stats = nullptr) {
  Renderer r(mesh, options(W, H));
  const Image got = r.render(cam, tf, g, stats);
  const Image want = test::referenceRender(mesh, cam, tf, W, H, ref);
  EXPECT_GT(coverage(want), 0.05) << name << ": the scene should cover the image";
  auto d = test::expectImagesClose(got, want, name, limit, 100.0);
  std::cout << name << ": max " << d.maxAbs << ", mean " << d.meanAbs << ", PSNR " << d.psnr << " dB\n";
}

struct BoxScene {
  TetMesh mesh = generateKuhnBox(6, Vec3(0, 0, 0), Vec3(1, 1, 1), 0.0, Vec3(1.0, 0.6, 0.3));
  Bounds bounds = mesh.bounds();
  TransferFunction tf = bumpyTf(mesh.scalarMin, mesh.scalarMax, bounds.diagonal());
};

}  // namespace

// An opaque plane through the box, oblique to the view: the rays stop inside
// cells (cut there and integrated up to the cut), cells behind are dropped;
// the surface's colour is attenuated by the volume in front.
TEST(DepthCut, PlaneThroughTheVolumeMatchesTheReference) {
  BoxScene s;
  const Plane plane{normalize(Vec3(1, 0.3, -0.2)), 0.55};
  for (bool parallel : {false, true}) {
    const Camera cam = presetCamera("iso", s.bounds, parallel);
    const int W = 64, H = 56;
    FrameGeometry g;
    test::ReferenceSurfaces ref;
    distances(plane, cam, W, H, g.opaque, ref);
    FrameStats st;
    compare(std::string("box.plane.black.") + (parallel ? "ortho" : "persp"), s.mesh, cam, s.tf, W, H, g, ref, 1e-5, &st);
    EXPECT_GT(st.culledBehindSurface + st.cellsBehindSurface, 0u) << "the plane hides part of the box";
    colours(W, H, g.opaque, ref);
    compare(std::string("box.plane.colour.") + (parallel ? "ortho" : "persp"), s.mesh, cam, s.tf, W, H, g, ref);
  }
}

// A curved surface: a sphere inside the box; cell data too (a constant
// scalar per cell, the same cut).
TEST(DepthCut, SphereInsideTheVolumeMatchesTheReference) {
  BoxScene s;
  const Sphere sphere{Vec3(0.5, 0.45, 0.55), 0.3};
  // (Off the box's axes: no pixel's ray lies in a cell face, where the
  // reference's choice of cell is arbitrary.)
  Camera cam = presetCamera("iso", s.bounds, false);
  cam.position = cam.position + Vec3(0.3, -0.2, 0.1);
  const int W = 60, H = 60;
  FrameGeometry g;
  test::ReferenceSurfaces ref;
  distances(sphere, cam, W, H, g.opaque, ref);
  colours(W, H, g.opaque, ref);
  compare("box.sphere.persp", s.mesh, cam, s.tf, W, H, g, ref);
  TetMesh cells = s.mesh;
  cells.cellScalars.resize(cells.cells.size());
  for (size_t c = 0; c < cells.cells.size(); ++c) cells.cellScalars[c] = float(s.mesh.scalarMin + (s.mesh.scalarMax - s.mesh.scalarMin) * double((c * 37) % 101) / 100.0);
  compare("box.sphere.celldata.persp", cells, cam, s.tf, W, H, g, ref, 5e-5);
  compare("box.celldata.persp", cells, cam, s.tf, W, H, FrameGeometry{}, test::ReferenceSurfaces{}, 5e-5);
}

// A surface inside a non-convex mesh with holes (the wing), seen from
// outside and from a camera inside the mesh (cells crossing the near plane).
TEST(DepthCut, SurfaceInsideANonConvexMesh) {
  const TetMesh m = generateWing(20000);
  const Bounds b = m.bounds();
  const TransferFunction tf = bumpyTf(m.scalarMin, m.scalarMax, b.diagonal());
  const Sphere sphere{Vec3(0.5, 0.7, 0.0), 0.35};
  Camera zoomed = presetCamera("iso", b, false);
  zoomed.focalPoint = Vec3(0.5, 0.8, 0.0);
  zoomed.zoom(3.0);
  const int W = 72, H = 72;
  FrameGeometry g;
  test::ReferenceSurfaces ref;
  distances(sphere, zoomed, W, H, g.opaque, ref);
  colours(W, H, g.opaque, ref);
  compare("wing.sphere.persp", m, zoomed, tf, W, H, g, ref, 5e-5);
  Camera inside;
  inside.position = Vec3(-1.0, 0.9, 0.35);
  inside.focalPoint = Vec3(0.6, 0.7, -0.1);
  inside.viewUp = Vec3(0, 0, 1);
  inside.viewAngle = 60;
  distances(sphere, inside, W, H, g.opaque, ref);
  colours(W, H, g.opaque, ref);
  compare("wing.sphere.inside.persp", m, inside, tf, W, H, g, ref, 5e-5);
}

// Semi-transparent fragments: on a plane cutting through cells (each
// segment it crosses is split there), on the box's cell faces (between
// cells: x = 0.5 seen along x), two layers on one ray, and in front of an
// opaque sphere (fragments behind it are hidden).
TEST(DepthCut, SemiTransparentFragmentsJoinTheMerge) {
  BoxScene s;
  const int W = 56, H = 48;
  {
    const Camera cam = presetCamera("iso", s.bounds, false);
    FrameGeometry g;
    test::ReferenceSurfaces ref;
    fragments(Plane{normalize(Vec3(0.2, 1, 0.4)), 0.7}, cam, W, H, 0.35f, g, ref);
    fragments(Sphere{Vec3(0.5, 0.5, 0.5), 0.25}, cam, W, H, 0.5f, g, ref);
    compare("box.fragments.inside.persp", s.mesh, cam, s.tf, W, H, g, ref);
    distances(Sphere{Vec3(0.45, 0.5, 0.5), 0.3}, cam, W, H, g.opaque, ref);
    colours(W, H, g.opaque, ref);
    compare("box.fragments.opaque.persp", s.mesh, cam, s.tf, W, H, g, ref);
  }
  {
    // Nearly along x, so the cell faces x = k / 6 face the camera (tilted: no
    // ray lies in a face).
    Camera cam = presetCamera("+x", s.bounds, true);
    cam.position = cam.position + Vec3(0, 0.071, 0.053);
    FrameGeometry g;
    test::ReferenceSurfaces ref;
    fragments(Plane{Vec3(1, 0, 0), 0.5}, cam, W, H, 0.4f, g, ref);
    compare("box.fragments.faces.ortho", s.mesh, cam, s.tf, W, H, g, ref);
  }
  {  // an opaque fragment (alpha 1) hides what lies behind it, early termination on
    const Camera cam = presetCamera("iso", s.bounds, false);
    FrameGeometry g;
    test::ReferenceSurfaces ref;
    fragments(Plane{normalize(Vec3(0.2, 1, 0.4)), 0.7}, cam, W, H, 1.0f, g, ref);
    fragments(Sphere{Vec3(0.5, 0.5, 0.5), 0.25}, cam, W, H, 0.5f, g, ref);
    for (double early : {0.999999, 1.0}) {
      RenderOptions o = options(W, H);
      o.earlyTermination = early;
      const Image got = Renderer(s.mesh, o).render(cam, s.tf, g);
      auto d = test::expectImagesClose(got, test::referenceRender(s.mesh, cam, s.tf, W, H, ref),
                                       "box.fragments.opaque_fragment", 1e-5, 100.0);
      std::cout << "box.fragments.opaque_fragment (early termination " << early << "): max " << d.maxAbs << "\n";
    }
  }
  {  // in the wing's holes and cells
    const TetMesh m = generateWing(20000);
    const Bounds b = m.bounds();
    Camera cam = presetCamera("+z", b, true);
    FrameGeometry g;
    test::ReferenceSurfaces ref;
    fragments(Plane{normalize(Vec3(0.1, 0.2, 1)), 0.02}, cam, W, H, 0.3f, g, ref);
    compare("wing.fragments.ortho", m, cam, bumpyTf(m.scalarMin, m.scalarMax, b.diagonal()), W, H, g, ref, 5e-5);
  }
}

// Depth out: the distance where the opacity first reaches the threshold,
// solved inside the segment, against the reference's bisection.
TEST(DepthCut, DepthOutMatchesTheReference) {
  BoxScene s;
  const int W = 48, H = 40;
  for (int scene = 0; scene < 3; ++scene) {
    const bool parallel = scene == 1;
    const Camera cam = presetCamera("iso", s.bounds, parallel);
    FrameGeometry g;
    test::ReferenceSurfaces ref;
    if (scene < 2) {  // (scene 2: the volume alone)
      distances(Plane{normalize(Vec3(1, 0.3, -0.2)), 0.75}, cam, W, H, g.opaque, ref);
      fragments(Sphere{Vec3(0.5, 0.5, 0.5), 0.3}, cam, W, H, 0.3f, g, ref);
    }
    for (double thr : {0.2, 0.5}) {
      g.depthOutOpacity = ref.depthOutOpacity = thr;
      Renderer r(s.mesh, options(W, H));
      const Image got = r.render(cam, s.tf, g);
      std::vector<double> want;
      const Image wantImg = test::referenceRender(s.mesh, cam, s.tf, W, H, ref, &want);
      ASSERT_EQ(got.depth.size(), want.size());
      size_t finite = 0, compared = 0;
      double worst = 0;
      for (size_t p = 0; p < want.size(); ++p) {
        // (A pixel whose final opacity is within rounding of the threshold may go either way.)
        if (std::fabs(double(wantImg.rgba[p * 4 + 3]) - thr) < 1e-4) continue;
        ++compared;
        ASSERT_EQ(std::isfinite(got.depth[p]), std::isfinite(want[p])) << "pixel " << p << ": " << got.depth[p] << " vs " << want[p];
        if (!std::isfinite(want[p])) continue;
        ++finite;
        worst = std::max(worst, std::fabs(double(got.depth[p]) - want[p]));
      }
      std::cout << "depth out " << (parallel ? "ortho" : "persp") << (scene == 2 ? " (volume alone)" : "") << " " << thr << ": " << finite << " of " << compared
                << " pixels reach it, max error " << worst << "\n";
      EXPECT_GT(finite, compared / 10);
      EXPECT_LT(worst, 2e-5 * s.bounds.diagonal());
      EXPECT_TRUE(Renderer(s.mesh, options(W, H)).render(cam, s.tf).depth.empty());
    }
  }
}

// A step in the transfer function (two control points at one value) and
// early termination at its default: the cut is exact through the step, and
// an opaque run still hides what is behind it (within 1 - 0.999999).
TEST(DepthCut, StepTransferFunctionAndEarlyTermination) {
  BoxScene s;
  TransferFunction tf = s.tf;
  const double lo = s.mesh.scalarMin, w = s.mesh.scalarMax - lo;
  tf.opacity = {{lo, 0.1}, {lo + 0.4 * w, 0.1}, {lo + 0.4 * w, 3.0}, {lo + w, 3.0}};
  tf.unitDistance = 0.05;
  const Camera cam = presetCamera("iso", s.bounds, false);
  const int W = 56, H = 48;
  FrameGeometry g;
  test::ReferenceSurfaces ref;
  distances(Plane{normalize(Vec3(0.3, 1, 0.2)), 0.6}, cam, W, H, g.opaque, ref);
  colours(W, H, g.opaque, ref);
  fragments(Sphere{Vec3(0.5, 0.5, 0.5), 0.35}, cam, W, H, 0.4f, g, ref);
  RenderOptions o = options(W, H);
  o.earlyTermination = 0.999999;
  FrameStats st;
  const Image got = Renderer(s.mesh, o).render(cam, tf, g, &st);
  const Image want = test::referenceRender(s.mesh, cam, tf, W, H, ref);
  auto d = test::expectImagesClose(got, want, "box.step.early", 1e-5, 100.0);
  std::cout << "box.step.early: max " << d.maxAbs << ", dropped behind opaque runs " << st.dropped << "\n";
  EXPECT_GT(st.dropped, 0u) << "early termination took part";
}

namespace {

// The part of a tetrahedron in front of a plane (n . x < c), in tetrahedra:
// the clipped polyhedron's faces (the tet's faces clipped, and the cap)
// fanned from its centroid. Scalars from the tet's own linear field.
void clipTet(const TetMesh& m, const Cell& cell, const Vec3& n, double c, TetMesh& out) {
  Vec3 P[4];
  double s[4], f[4];
  for (int k = 0; k < 4; ++k) {
    const Node& nd = m.nodes[cell.v[k]];
    P[k] = Vec3(nd.x, nd.y, nd.z), s[k] = nd.s, f[k] = dot(n, P[k]) - c;
  }
  int inside = 0;
  for (double v : f) inside += v < 0;
  if (inside == 0) return;
  struct V {
    Vec3 x;
    double s;
  };
  auto edge = [&](int a, int b) {  // (from the lower node id: both cells of a face find the same point)
    if (cell.v[a] > cell.v[b]) std::swap(a, b);
    const double t = f[a] / (f[a] - f[b]);
    return V{P[a] + t * (P[b] - P[a]), s[a] + t * (s[b] - s[a])};
  };
  static const int faces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  std::vector<std::vector<V>> polys;
  std::vector<V> cap;
  for (const auto& fc : faces) {
    std::vector<V> poly;
    for (int i = 0; i < 3; ++i) {
      const int a = fc[i], b = fc[(i + 1) % 3];
      if (f[a] < 0) poly.push_back({P[a], s[a]});
      if ((f[a] < 0) != (f[b] < 0)) {
        poly.push_back(edge(a, b));
        cap.push_back(poly.back());
      }
    }
    if (poly.size() >= 3) polys.push_back(poly);
  }
  if (cap.size() >= 3) {  // the cap: the crossing points (each twice) ordered around their centre
    std::vector<V> u;
    for (const V& v : cap) {
      bool dup = false;
      for (const V& w : u) dup |= length(w.x - v.x) < 1e-12;
      if (!dup) u.push_back(v);
    }
    Vec3 ctr(0, 0, 0);
    for (const V& v : u) ctr = ctr + (1.0 / double(u.size())) * v.x;
    const Vec3 e1 = normalize(u[0].x - ctr), e2 = cross(n, e1);
    std::sort(u.begin(), u.end(), [&](const V& a, const V& b) {
      return std::atan2(dot(a.x - ctr, e2), dot(a.x - ctr, e1)) < std::atan2(dot(b.x - ctr, e2), dot(b.x - ctr, e1));
    });
    if (u.size() >= 3) polys.push_back(u);
  }
  Vec3 ctr(0, 0, 0);
  double sc = 0;
  size_t count = 0;
  for (const auto& poly : polys)
    for (const V& v : poly) ctr = ctr + v.x, sc += v.s, ++count;
  ctr = (1.0 / double(count)) * ctr, sc /= double(count);
  auto node = [&](const V& v) {
    out.nodes.push_back({float(v.x.x), float(v.x.y), float(v.x.z), float(v.s)});
    return uint32_t(out.nodes.size() - 1);
  };
  const uint32_t centre = node({ctr, sc});
  for (const auto& poly : polys)
    for (size_t i = 1; i + 1 < poly.size(); ++i) {
      Cell t{{centre, node(poly[0]), node(poly[i]), node(poly[i + 1])}};
      out.cells.push_back(t);
    }
}

}  // namespace

// The cut image of an opaque plane with no colour of its own equals the
// image of the mesh clipped exactly at the plane (every cell cut by the
// plane replaced by its front part in tetrahedra).
TEST(DepthCut, OpaquePlaneGivesTheClippedMeshImage) {
  BoxScene s;
  const Vec3 n = normalize(Vec3(0.8, -0.4, 0.5));
  const double c = 0.5371;
  TetMesh clipped;  // the camera's side of the plane, n . x > c
  for (const Cell& cell : s.mesh.cells) clipTet(s.mesh, cell, -1.0 * n, -c, clipped);
  clipped.field = s.mesh.field, clipped.scalarMin = s.mesh.scalarMin, clipped.scalarMax = s.mesh.scalarMax;
  for (bool parallel : {false, true}) {
    Camera cam = presetCamera("iso", s.bounds, parallel);
    ASSERT_GT(dot(n, cam.position), c) << "the camera on the kept side";
    const int W = 64, H = 64;
    FrameGeometry g;
    test::ReferenceSurfaces ref;
    distances(Plane{n, c}, cam, W, H, g.opaque, ref);
    g.opaque.rgba.assign(size_t(W) * size_t(H) * 4, 0.0f);  // a surface of no colour: the volume alone
    FrameStats st;
    const Image cut = Renderer(s.mesh, options(W, H)).render(cam, s.tf, g, &st);
    const Image want = Renderer(clipped, options(W, H)).render(cam, s.tf);
    EXPECT_GT(coverage(want), 0.05);
    const std::string name = std::string("box.clipped.") + (parallel ? "ortho" : "persp");
    ref.color.assign(size_t(W) * size_t(H) * 4, 0.0);
    auto r = test::expectImagesClose(cut, test::referenceRender(s.mesh, cam, s.tf, W, H, ref), name + ".reference", 1e-5, 100.0);
    std::cout << name << " against the reference: max " << r.maxAbs << "\n";
    auto d = test::expectImagesClose(cut, want, name, 1e-5, 100.0);
    std::cout << name << ": max " << d.maxAbs << ", mean " << d.meanAbs << ", culled segments "
              << st.culledBehindSurface << ", cells " << st.cellsBehindSurface << "\n";
  }
}

// Native cells (hexahedra, wedges, pyramids) cut by an opaque plane, with
// fragments, against the cell reference's intervals stopped at the plane.
TEST(DepthCut, NativeCellsCutMatchTheCellReference) {
  UnstructuredGrid grid = test::hybridMesh(3, true);
  for (double& x : grid.points) x = double(float(x));
  for (auto& a : grid.pointData)
    for (double& v : a.values) v = double(float(v));
  const TetMesh mesh = tetrahedralize(grid, {"field", false});
  const std::vector<test::RefCell> cells = test::refCellsFromGrid(grid, "field");
  const Bounds b = mesh.bounds();
  const TransferFunction tf = bumpyTf(mesh.scalarMin, mesh.scalarMax, b.diagonal());
  const Camera cam = presetCamera("iso", b, false);
  const int W = 40, H = 36;
  const Plane plane{normalize(Vec3(1, 0.2, -0.3)), dot(normalize(Vec3(1, 0.2, -0.3)), b.center())};
  FrameGeometry g;
  test::ReferenceSurfaces ignored;
  distances(plane, cam, W, H, g.opaque, ignored);
  fragments(Sphere{b.center(), 0.25 * b.diagonal()}, cam, W, H, 0.3f, g, ignored);
  const Image got = Renderer(mesh, options(W, H)).render(cam, tf, g);
  Image want(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * size_t(W) + size_t(x);
      const test::Ray ray = test::pixelRay(cam, W, H, x, y);
      const double stop = double(g.opaque.distance[p]);
      struct Item {
        double t0, t1;
        int cell;
        const SurfaceFragment* frag;
      };
      std::vector<Item> items;
      std::vector<double> at;
      for (const SurfaceFragment& f : g.fragments)
        if (f.pixel == packPixel(uint32_t(x), uint32_t(y)) && double(f.distance) < stop) {
          items.push_back({double(f.distance), double(f.distance), -1, &f});
          at.push_back(double(f.distance));
        }
      for (size_t c = 0; c < cells.size(); ++c)
        for (const test::RayInterval& iv : test::rayCellIntervals(cells[c], ray)) {
          const double t1 = std::min(iv.t1, stop);
          if (!(t1 > iv.t0)) continue;
          std::vector<double> cut = {iv.t0};
          for (double t : at)
            if (t > iv.t0 && t < t1) cut.push_back(t);
          std::sort(cut.begin(), cut.end());
          cut.push_back(t1);
          for (size_t k = 0; k + 1 < cut.size(); ++k) items.push_back({cut[k], cut[k + 1], int(c), nullptr});
        }
      std::sort(items.begin(), items.end(), [](const Item& l, const Item& r) {
        return l.t0 != r.t0 ? l.t0 < r.t0 : l.t1 < r.t1;
      });
      double C[3] = {0, 0, 0}, T = 1;
      for (const Item& it : items) {
        if (it.frag) {
          C[0] += T * it.frag->r, C[1] += T * it.frag->g, C[2] += T * it.frag->b;
          T *= 1 - it.frag->a;
        } else {
          test::integrateCellInterval(cells[size_t(it.cell)], ray, it.t0, it.t1, tf, C, T);
        }
      }
      if (std::isfinite(stop)) T *= 0;  // opaque black behind
      float* o = want.pixel(x, y);
      o[0] = float(C[0]), o[1] = float(C[1]), o[2] = float(C[2]), o[3] = float(1 - T);
    }
  EXPECT_GT(coverage(want), 0.05);
  auto d = test::expectImagesClose(got, want, "hybrid.cut.persp", 1e-5, 100.0);
  std::cout << "hybrid.cut.persp: max " << d.maxAbs << ", mean " << d.meanAbs << "\n";
}

// The same bits for any thread count and any rank count (in-process ranks,
// round robin from rank 0), with an opaque layer, fragments and depth out;
// the layer given on one rank or split over the ranks gives the same image.
TEST(DepthCut, SameImageOverThreadsAndRanks) {
  const TetMesh m = generateWing(20000);
  const Bounds b = m.bounds();
  const TransferFunction tf = bumpyTf(m.scalarMin, m.scalarMax, b.diagonal());
  const Camera cam = presetCamera("iso", b, false);
  const int W = 64, H = 48;
  FrameGeometry g;
  test::ReferenceSurfaces ignored;
  distances(Sphere{Vec3(0.5, 0.7, 0.0), 0.4}, cam, W, H, g.opaque, ignored);
  colours(W, H, g.opaque, ignored);
  fragments(Plane{normalize(Vec3(0.1, 0.2, 1)), 0.02}, cam, W, H, 0.3f, g, ignored);
  g.depthOutOpacity = 0.3;
  const Image base = Renderer(m, options(W, H)).render(cam, tf, g);
  ASSERT_EQ(base.depth.size(), size_t(W) * size_t(H));
  for (int threads : {2, 3}) {
    const Image img = Renderer(m, options(W, H, threads)).render(cam, tf, g);
    EXPECT_EQ(img.rgba, base.rgba) << threads << " threads";
    EXPECT_EQ(img.depth, base.depth) << threads << " threads";
  }
  for (SimdPath p : availableSimdPaths()) {
    RenderOptions o = options(W, H);
    o.simd = p;
    const Image img = Renderer(m, o).render(cam, tf, g);
    EXPECT_EQ(img.rgba, base.rgba) << simdPathName(p);
    EXPECT_EQ(img.depth, base.depth) << simdPathName(p);
  }
  for (int P : {2, 3}) {
    Image whole;  // the layer on rank 0
    for (bool split : {false, true}) {
      Image got;
      std::mutex mu;
      comm::LocalGroup::run(P, [&](Transport& t) {
        // Rank 0 holds the mesh (round robin); the layer on rank 0, or each
        // rank the rows y = rank (mod P) of it and its share of the fragments.
        RenderOptions o = options(W, H);
        o.distribution = Distribution::RoundRobin;
        MeshPart mp = viewAsPart(m);
        if (t.rank() != 0) mp = MeshPart{};
        FrameGeometry mine;
        mine.depthOutOpacity = g.depthOutOpacity;
        if (!split) {
          if (t.rank() == 0) mine = g;
        } else {
          mine.opaque = OpaqueLayer(W, H);
          mine.opaque.rgba.assign(size_t(W) * size_t(H) * 4, 0.0f);
          for (int y = t.rank(); y < H; y += P)
            for (int x = 0; x < W; ++x) {
              const size_t p = size_t(y) * size_t(W) + size_t(x);
              mine.opaque.distance[p] = g.opaque.distance[p];
              for (int k = 0; k < 4; ++k) mine.opaque.rgba[p * 4 + size_t(k)] = g.opaque.rgba[p * 4 + size_t(k)];
            }
          for (size_t i = size_t(t.rank()); i < g.fragments.size(); i += size_t(P)) mine.fragments.push_back(g.fragments[i]);
        }
        Renderer r(mp, o, &t);
        Image img = r.render(cam, tf, mine);
        if (t.rank() == 0) {
          std::lock_guard<std::mutex> lock(mu);
          got = std::move(img);
        }
      });
      // Against one rank: within 1e-6, as without surfaces (the k-d tree, and
      // so the order in which a pixel's segments merge, depends on the rank
      // count: tests/mpi); the same P with the layer split or not: bit for bit.
      const ImageDiff d = diffImages(got, base);
      EXPECT_LE(d.maxAbs, 1e-6) << P << " ranks" << (split ? ", layer split over them" : "");
      ASSERT_EQ(got.depth.size(), base.depth.size());
      for (size_t p = 0; p < base.depth.size(); ++p)
        if (std::isfinite(base.depth[p]) || std::isfinite(got.depth[p])) {
          EXPECT_NEAR(got.depth[p], base.depth[p], 1e-5 * b.diagonal()) << P << " ranks, pixel " << p;
        }
      if (!split) {
        whole = got;
      } else {
        EXPECT_EQ(got.rgba, whole.rgba) << P << " ranks: the layer on rank 0 or split over the ranks";
        EXPECT_EQ(got.depth, whole.depth) << P << " ranks: the layer on rank 0 or split over the ranks";
      }
    }
  }
}

// Bad geometry is an InputError naming what is wrong.
TEST(DepthCut, BadGeometryIsAnError) {
  BoxScene s;
  const Camera cam = presetCamera("iso", s.bounds, false);
  Renderer r(s.mesh, options(16, 16));
  FrameGeometry g;
  g.opaque = OpaqueLayer(15, 16);
  EXPECT_THROW(r.render(cam, s.tf, g), InputError);
  g.opaque = OpaqueLayer(16, 16);
  g.opaque.distance[5] = std::nanf("");
  EXPECT_THROW(r.render(cam, s.tf, g), InputError);
  g.opaque.distance[5] = -1.0f;
  EXPECT_THROW(r.render(cam, s.tf, g), InputError);
  g.opaque.distance[5] = 1.0f;
  g.opaque.rgba.assign(10, 0.0f);
  EXPECT_THROW(r.render(cam, s.tf, g), InputError);
  g.opaque.rgba.clear();
  g.fragments.push_back({packPixel(16, 0), 1.0f, 0, 0, 0, 0.5f});
  EXPECT_THROW(r.render(cam, s.tf, g), InputError);
  g.fragments = {{packPixel(1, 1), 1.0f, 0, 0, 0, 1.5f}};
  EXPECT_THROW(r.render(cam, s.tf, g), InputError);
  g.fragments.clear();
  g.depthOutOpacity = 2;
  EXPECT_THROW(r.render(cam, s.tf, g), InputError);
}
