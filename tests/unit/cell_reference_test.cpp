// Self-tests of the native-cell float64 reference (tests/reference/
// cell_reference.*) against things it does not share code with: the
// tetrahedral reference on the same volume split into tetrahedra, closed
// forms, a subdivided cell, and degenerate hexahedra standing in for wedges
// and pyramids.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>

#include "cell_scenes.hpp"
#include "reference/cell_reference.hpp"
#include "reference/reference_integrator.hpp"
#include "scenes.hpp"
#include "test_util.hpp"
#include "tetvr/camera.hpp"

namespace tetvr::test {
namespace {

TransferFunction sceneTf(bool step = false) {
  TransferFunction tf;
  tf.colors = {{-1.0, 0.2, 0.3, 0.9}, {0.0, 0.9, 0.9, 0.2}, {0.4, 1.0, 0.4, 0.1}, {1.2, 0.9, 0.1, 0.1}};
  tf.opacity = {{-1.0, 0.1}, {-0.2, 0.9}, {0.3, 0.25}, {1.2, 0.6}};
  if (step) tf.opacity = {{-1.0, 0.1}, {-0.2, 0.9}, {0.1, 0.9}, {0.1, 0.2}, {1.2, 0.6}};
  tf.unitDistance = 0.5;
  return tf;
}

// A linear field with dyadic coefficients: exact in float on dyadic points.
double linearField(Vec3 p) { return 0.5 * p.x - 0.25 * p.y + 0.75 * p.z + 0.125; }
UnstructuredGrid withLinearField(UnstructuredGrid g) {
  for (size_t i = 0; i < g.pointCount(); ++i) g.pointData[0].values[i] = linearField(g.point(i));
  return g;
}

// The grid's cells as tetrahedra covering the same volume (planar faces
// only), written here apart from tetvr's own tetrahedralization. Conformity
// between cells does not matter to the tetrahedral reference.
TetMesh splitIntoTets(const UnstructuredGrid& g, const std::vector<double>* cellValues) {
  TetMesh m;
  for (size_t i = 0; i < g.pointCount(); ++i) {
    const Vec3 p = g.point(i);
    m.nodes.push_back({float(p.x), float(p.y), float(p.z), float(g.pointData[0].values[i])});
  }
  static const int hexTets[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
  static const int voxelAsHex[8] = {0, 1, 3, 2, 4, 5, 7, 6};
  static const int wedgeTets[3][4] = {{0, 1, 2, 5}, {0, 1, 5, 4}, {0, 4, 5, 3}};
  static const int pyramidTets[2][4] = {{0, 1, 2, 4}, {0, 2, 3, 4}};
  static const int tetTets[1][4] = {{0, 1, 2, 3}};
  for (size_t c = 0; c < g.cellCount(); ++c) {
    const int64_t* ids = &g.connectivity[size_t(g.offsets[c])];
    int64_t v[8];
    for (int k = 0; k < g.offsets[c + 1] - g.offsets[c]; ++k) v[k] = ids[g.types[c] == 11 ? voxelAsHex[k] : k];
    auto add = [&](const int (*t)[4], int n) {
      for (int q = 0; q < n; ++q) {
        m.cells.push_back({{uint32_t(v[t[q][0]]), uint32_t(v[t[q][1]]), uint32_t(v[t[q][2]]), uint32_t(v[t[q][3]])}});
        if (cellValues) m.cellScalars.push_back(float((*cellValues)[c]));
      }
    };
    switch (g.types[c]) {
      case 10: add(tetTets, 1); break;
      case 11:
      case 12: add(hexTets, 6); break;
      case 13: add(wedgeTets, 3); break;
      case 14: add(pyramidTets, 2); break;
      default: ADD_FAILURE() << "unexpected cell type " << int(g.types[c]);
    }
  }
  return m;
}

// The tetrahedra as RefCells.
std::vector<RefCell> asRefCells(const TetMesh& m) {
  std::vector<RefCell> cells;
  for (const Cell& t : m.cells) {
    RefCell rc;
    rc.type = 10;
    for (uint32_t v : t.v) {
      const Node& nd = m.nodes[v];
      rc.x.push_back(Vec3(nd.x, nd.y, nd.z));
      rc.s.push_back(nd.s);
    }
    cells.push_back(rc);
  }
  return cells;
}

// Views of a scene: perspective, parallel, inside, and an oblique one. The
// parallel view is moved off the lattice: on a dyadic grid a pixel row can
// otherwise lie exactly in a face (measure zero, but then both cells count it).
std::vector<Camera> sceneCameras(const Bounds& b) {
  Camera parallel = presetCamera("+y", b, true);
  parallel.position = parallel.position + Vec3(0.0123, 0, 0.0071);
  parallel.focalPoint = parallel.focalPoint + Vec3(0.0123, 0, 0.0071);
  std::vector<Camera> cams = {presetCamera("iso", b, false), parallel, insideCamera(b)};
  Camera tilted = presetCamera("-x", b, false);
  tilted.position = tilted.position + Vec3(0.3, 0.7, -0.4);
  cams.push_back(tilted);
  return cams;
}

double maxAlpha(const Image& img) {
  double a = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) a = std::max(a, double(img.pixel(x, y)[3]));
  return a;
}

struct Timer {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
};

// (a) A field linear in x is reproduced by every cell type's shape functions
// (they interpolate x and s alike), so on cells with planar faces the image
// is the tetrahedral image of the same volume.
TEST(CellReference, LinearFieldGivesTheTetrahedralImage) {
  // Dyadic coordinates (n = 4): the tetrahedral reference's float nodes hold them exactly.
  const UnstructuredGrid scenes[] = {shearedHexGrid(4), voxelGrid(3), wedgeLayer(4, 2, false), pyramidLayer(4, 1, false),
                                     hybridMesh(4, false)};
  for (bool step : {false, true}) {
    const TransferFunction tf = sceneTf(step);
    for (const UnstructuredGrid& g0 : scenes) {
      // The step TF on the hexahedra and the hybrid only (test time).
      if (step && g0.source != "sheared_hex_grid" && g0.source != "hybrid_mesh") continue;
      const UnstructuredGrid g = withLinearField(g0);
      const std::vector<RefCell> cells = refCellsFromGrid(g, "field");
      const TetMesh tets = splitIntoTets(g, nullptr);
      int view = 0;
      for (const Camera& cam : sceneCameras(gridBounds(g))) {
        const std::string name = "cellref_linear_" + g.source + (step ? "_step" : "") + "_view" + std::to_string(view++);
        Timer timer;
        const Image want = referenceRender(tets, cam, tf, 32, 32);
        const double tTet = timer.seconds();
        const Image got = referenceRenderCells(cells, cam, tf, 32, 32);
        // The tetrahedral reference's midpoint sub-steps are good to ~3e-7.
        const ImageDiff d = expectImagesClose(got, want, name, 4e-7, 120);
        // The same tetrahedra through this reference (its triangle faces and
        // linear inversion): equal to float rounding.
        const ImageDiff e = expectImagesClose(referenceRenderCells(asRefCells(tets), cam, tf, 32, 32), got,
                                              name + "_as_tets", 1.2e-7, 130);
        std::printf("%s: max %.2e mean %.2e, as tets here %.2e (tet reference %.2fs, cell reference %.2fs)\n",
                    name.c_str(), d.maxAbs, d.meanAbs, e.maxAbs, tTet, timer.seconds() - tTet);
      }
    }
  }
}

// (e) Cell data: constant in each cell, against the tetrahedral reference
// with each tetrahedron carrying its cell's value.
TEST(CellReference, CellDataGivesTheTetrahedralImage) {
  const TransferFunction tf = sceneTf(true);
  for (const UnstructuredGrid& g : {hybridMesh(4, false), wedgeLayer(4, 2, false), shearedHexGrid(4)}) {
    const std::vector<RefCell> cells = refCellsFromGrid(g, "field");
    const std::vector<double> values = cellValuesFromGrid(g, "cellfield");
    const TetMesh tets = splitIntoTets(g, &values);
    int view = 0;
    for (const Camera& cam : sceneCameras(gridBounds(g))) {
      const std::string name = "cellref_celldata_" + g.source + "_view" + std::to_string(view++);
      expectImagesClose(referenceRenderCells(cells, values, cam, tf, 32, 32), referenceRender(tets, cam, tf, 32, 32),
                        name, 1.2e-7, 130);
    }
  }
}

// (c) A constant extinction: alpha = 1 - exp(-tau L) and colour c alpha,
// with L the ray's exact length inside an axis-aligned box (slab test), for
// voxels and hexahedra filling the box, the camera outside and inside.
TEST(CellReference, ConstantTauMatchesTheClosedForm) {
  TransferFunction tf;
  tf.colors = {{-5.0, 0.7, 0.5, 0.2}, {5.0, 0.7, 0.5, 0.2}};
  tf.opacity = {{-5.0, 0.8}, {5.0, 0.8}};
  tf.unitDistance = 0.6;
  const double tau = 0.8 / 0.6;
  for (int type : {11, 12}) {
    const UnstructuredGrid g = latticeHexGrid(
        3, [](int i, int j, int k) { return Vec3(-0.6 + 0.4 * i, -0.3 + 0.2 * j, -0.45 + 0.3 * k); }, "box", type);
    const Bounds box = gridBounds(g);
    const std::vector<RefCell> cells = refCellsFromGrid(g, "field");
    // Also a parallel view (32 x 28, scale 0.875: pixels 1/16 apart) with
    // a column of pixel centres in the shared face plane x = -0.2 and a row
    // in z = 0.15 (to rounding): those stretches are counted once.
    std::vector<Camera> cams = sceneCameras(box);
    Camera inFaces;
    inFaces.position = Vec3(-0.2 + 31 / 32.0, -3, 0.15 - 0.875 + 1 / 32.0);
    inFaces.focalPoint = Vec3(inFaces.position.x, 0, inFaces.position.z);
    inFaces.parallelScale = 0.875;
    inFaces.viewUp = Vec3(0, 0, 1);
    inFaces.parallel = true;
    cams.push_back(inFaces);
    int view = 0;
    for (Camera cam : cams) {
      const int W = 32, H = 28;
      resetCellReferenceStats();
      const Image got = referenceRenderCells(cells, cam, tf, W, H);
      if (view == int(cams.size()) - 1) {
        EXPECT_GT(cellReferenceStats().overlaps, 0u) << "no ray lay in a face";
      }
      double worst = 0;
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          const Ray r = pixelRay(cam, W, H, x, y);
          double t0 = 0, t1 = 1e300;
          for (int k = 0; k < 3; ++k) {
            const double a = (box.lo[k] - r.origin[k]) / r.dir[k], b = (box.hi[k] - r.origin[k]) / r.dir[k];
            t0 = std::max(t0, std::min(a, b)), t1 = std::min(t1, std::max(a, b));
          }
          const double L = std::max(0.0, t1 - t0), alpha = 1 - std::exp(-tau * L);
          const double want[4] = {0.7 * alpha, 0.5 * alpha, 0.2 * alpha, alpha};
          for (int q = 0; q < 4; ++q) worst = std::max(worst, std::fabs(got.pixel(x, y)[q] - want[q]));
        }
      EXPECT_LT(worst, 1e-7) << "type " << type << " view " << view;
      ++view;
    }
  }
}

// The integration itself, to ~1e-9: a field linear in x along rays through a
// voxel and a rotated cube (exact entry and exit from slab tests in the
// cell's frame) against the tetrahedral reference's midpoint sums with
// 200000 sub-steps per segment (error ~1e-10).
TEST(CellReference, IntegrationMatchesFineMidpointSums) {
  const TransferFunction tf = sceneTf(true);
  const Vec3 g(0.9, -0.6, 1.1);
  const double c0 = 0.05, size = 0.8;
  const double ca = std::cos(0.7), sa = std::sin(0.7), cb = std::cos(0.4), sb = std::sin(0.4);
  // Columns of a rotation (about z by 0.7, then about x by 0.4).
  const Vec3 R[3] = {Vec3(ca, sa * cb, sa * sb), Vec3(-sa, ca * cb, ca * sb), Vec3(0, -sb, cb)};
  for (int type : {11, 12}) {
    for (bool rotated : {false, true}) {
      if (type == 11 && rotated) continue;
      static const int hexCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
      const Vec3 origin(-0.4, -0.35, -0.3);
      auto world = [&](Vec3 l) { return rotated ? origin + l.x * R[0] + l.y * R[1] + l.z * R[2] : origin + l; };
      RefCell cell;
      cell.type = type;
      for (int k = 0; k < 8; ++k) {
        const int a = type == 11 ? k & 1 : hexCorner[k][0], b = type == 11 ? (k >> 1) & 1 : hexCorner[k][1],
                  cc = type == 11 ? k >> 2 : hexCorner[k][2];
        const Vec3 p = world(Vec3(size * a, size * b, size * cc));
        cell.x.push_back(p);
        cell.s.push_back(dot(g, p) + c0);
      }
      double worst = 0;
      int hits = 0;
      for (int k = 0; k < 40; ++k) {
        const Vec3 from(2.5 * std::cos(0.37 * k), 2.5 * std::sin(0.37 * k) * std::cos(0.23 * k), 1.7 * std::sin(0.23 * k));
        const Vec3 to = world(Vec3(size * (0.5 + 0.45 * std::sin(1.3 * k)), size * (0.5 + 0.45 * std::cos(0.9 * k)),
                                   size * (0.5 + 0.45 * std::sin(2.1 * k + 1))));
        const Ray ray{from, normalize(to - from)};
        // The ray in the cell's frame, clipped to [0, size]^3.
        Vec3 o = ray.origin - origin, d = ray.dir;
        if (rotated) o = Vec3(dot(o, R[0]), dot(o, R[1]), dot(o, R[2])), d = Vec3(dot(d, R[0]), dot(d, R[1]), dot(d, R[2]));
        double t0 = 0, t1 = 1e300;
        for (int q = 0; q < 3; ++q) {
          const double a = (0 - o[q]) / d[q], b = (size - o[q]) / d[q];
          t0 = std::max(t0, std::min(a, b)), t1 = std::min(t1, std::max(a, b));
        }
        ASSERT_GT(t1, t0);
        double C[3] = {0, 0, 0}, T = 1;
        integrateSegment(tf, dot(g, ray.origin + t0 * ray.dir) + c0, dot(g, ray.origin + t1 * ray.dir) + c0, t1 - t0, C,
                         T, 200000);
        const auto got = referenceRayCells({cell}, nullptr, ray, tf);
        for (int q = 0; q < 3; ++q) worst = std::max(worst, std::fabs(got[size_t(q)] - C[q]));
        worst = std::max(worst, std::fabs(got[3] - (1 - T)));
        ++hits;
      }
      std::printf("type %d%s: %d rays, max difference %.2e\n", type, rotated ? " rotated" : "", hits, worst);
      EXPECT_LT(worst, 2e-9) << "type " << type << (rotated ? " rotated" : "");
    }
  }
}

// Curved cells with a field linear in x: the isoparametric field is then
// s = g.p + c exactly, so along each run of intervals (curved faces, found
// here) the colour is the linear-segment integral of the tetrahedral
// reference's fine midpoint sums: this checks the inversion along the ray.
TEST(CellReference, CurvedCellsReproduceALinearField) {
  const TransferFunction tf = sceneTf(true);
  for (UnstructuredGrid g : {curvedHexGrid(3, 0.12), wedgeLayer(3, 2, true), pyramidLayer(3, 1, true), hybridMesh(3, true)}) {
    g = withLinearField(g);
    const std::vector<RefCell> cells = refCellsFromGrid(g, "field");
    const Camera cam = presetCamera("iso", gridBounds(g), false);
    double worst = 0;
    for (int y = 2; y < 24; y += 3)
      for (int x = 2; x < 24; x += 3) {
        const Ray ray = pixelRay(cam, 24, 24, x, y);
        std::vector<RayInterval> all;
        for (const RefCell& c : cells)
          for (const RayInterval& iv : rayCellIntervals(c, ray)) all.push_back(iv);
        std::sort(all.begin(), all.end(), [](auto& a, auto& b) { return a.t0 < b.t0; });
        double C[3] = {0, 0, 0}, T = 1;
        auto sAt = [&](double t) { return linearField(ray.origin + t * ray.dir); };
        for (size_t k = 0; k < all.size();) {  // runs of abutting intervals
          size_t e = k;
          while (e + 1 < all.size() && std::fabs(all[e + 1].t0 - all[e].t1) < 1e-12) ++e;
          integrateSegment(tf, sAt(all[k].t0), sAt(all[e].t1), all[e].t1 - all[k].t0, C, T, 200000);
          k = e + 1;
        }
        const auto got = referenceRayCells(cells, nullptr, ray, tf);
        for (int q = 0; q < 3; ++q) worst = std::max(worst, std::fabs(got[size_t(q)] - C[q]));
        worst = std::max(worst, std::fabs(got[3] - (1 - T)));
      }
    std::printf("%s: max difference %.2e\n", g.source.c_str(), worst);
    EXPECT_LT(worst, 2e-9) << g.source;
  }
}

// (b) Cutting a curved hexahedron into 8 (and 64) carrying its own field
// keeps the image: the children's trilinear maps are the parent's restricted.
TEST(CellReference, SubdividedCurvedCellsKeepTheImage) {
  const TransferFunction tf = sceneTf(true);
  // One strongly curved cell (cut into 8 and 64), and a small curved grid (cut into 8).
  const UnstructuredGrid one = curvedHexGrid(1, 0.18), grid = curvedHexGrid(2, 0.12);
  for (const UnstructuredGrid& g : {one, grid}) {
    std::vector<UnstructuredGrid> cuts = {subdivideHexes(g)};
    if (g.cellCount() == 1) cuts.push_back(subdivideHexes(cuts[0]));
    const std::vector<RefCell> whole = refCellsFromGrid(g, "field");
    int view = 0;
    for (const Camera& cam : sceneCameras(gridBounds(g))) {
      const std::string name = "cellref_subdivided_" + std::to_string(g.cellCount()) + "_view" + std::to_string(view++);
      const Image want = referenceRenderCells(whole, cam, tf, 32, 32);
      EXPECT_GT(maxAlpha(want), 0.2) << name << ": the cells should be visible";
      for (const UnstructuredGrid& cut : cuts) {
        const std::string n = name + "_x" + std::to_string(cut.cellCount() / g.cellCount());
        const ImageDiff d =
            expectImagesClose(referenceRenderCells(refCellsFromGrid(cut, "field"), cam, tf, 32, 32), want, n, 1e-7, 130);
        std::printf("%s: max %.2e (max alpha %.3f)\n", n.c_str(), d.maxAbs, maxAlpha(want));
      }
    }
  }
}

// (d) A wedge is a hexahedron with nodes (0,1,2,2,3,4,5,5) and a pyramid one
// with nodes (0,1,2,3,4,4,4,4): the same field through other faces (some of
// them collapsed) and another inversion.
RefCell asDegenerateHex(const RefCell& c) {
  static const int wedge[8] = {0, 1, 2, 2, 3, 4, 5, 5}, pyramid[8] = {0, 1, 2, 3, 4, 4, 4, 4};
  const int* map = c.type == 13 ? wedge : pyramid;
  RefCell h;
  h.type = 12;
  for (int k = 0; k < 8; ++k) h.x.push_back(c.x[size_t(map[k])]), h.s.push_back(c.s[size_t(map[k])]);
  return h;
}

TEST(CellReference, WedgesAndPyramidsMatchDegenerateHexahedra) {
  const TransferFunction tf = sceneTf(true);
  for (const UnstructuredGrid& g : {wedgeLayer(3, 2, true), pyramidLayer(3, 1, true)}) {
    const std::vector<RefCell> cells = refCellsFromGrid(g, "field");
    std::vector<RefCell> hexes;
    for (const RefCell& c : cells) hexes.push_back(asDegenerateHex(c));
    int view = 0;
    for (const Camera& cam : sceneCameras(gridBounds(g))) {
      const std::string name = "cellref_degenerate_" + g.source + "_view" + std::to_string(view++);
      const Image want = referenceRenderCells(cells, cam, tf, 32, 32);
      EXPECT_GT(maxAlpha(want), 0.2) << name << ": the cells should be visible";
      const ImageDiff d = expectImagesClose(referenceRenderCells(hexes, cam, tf, 32, 32), want, name, 1e-7, 130);
      std::printf("%s: max %.2e (max alpha %.3f)\n", name.c_str(), d.maxAbs, maxAlpha(want));
    }
  }
}

// The shape functions are VTK's: at each node its own reference corner, a
// partition of unity, and the voxel's and wedge's node orders.
TEST(CellReference, ShapeFunctionsInterpolateTheNodes) {
  const std::vector<std::pair<int, std::vector<Vec3>>> corners = {
      {10, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
      {11, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}},
      {12, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}},
      {13, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}}},
      {14, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}}}};
  for (const auto& [type, pc] : corners) {
    RefCell c;
    c.type = type;
    for (size_t i = 0; i < pc.size(); ++i) {
      c.x.push_back(Vec3(std::sin(1.0 + double(i)), std::cos(2.0 * double(i)), 0.1 * double(i * i)));
      c.s.push_back(0.0);
    }
    for (size_t i = 0; i < pc.size(); ++i) {
      for (size_t j = 0; j < pc.size(); ++j) c.s[j] = i == j ? 1.0 : 0.0;
      EXPECT_NEAR(cellScalar(c, pc[i]), 1.0, 1e-15) << type;
      const Vec3 p = cellPoint(c, pc[i]);
      EXPECT_NEAR(length(p - c.x[i]), 0.0, 1e-15) << type << " node " << i;
    }
    for (double& s : c.s) s = 1.0;
    EXPECT_NEAR(cellScalar(c, Vec3(0.2, 0.3, 0.4)), 1.0, 1e-15) << type;
  }
}

// Intervals through a curved cell: each end lies on the cell's boundary and
// each midpoint inside; a convex grid's cells tile every ray without gaps
// or overlaps (one run from entry to exit).
TEST(CellReference, IntervalsTileTheRay) {
  const UnstructuredGrid g = curvedHexGrid(3, 0.12);
  const std::vector<RefCell> cells = refCellsFromGrid(g, "field");
  const Camera cam = presetCamera("iso", gridBounds(g), false);
  resetCellReferenceStats();
  size_t checked = 0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x) {
      const Ray r = pixelRay(cam, 24, 24, x, y);
      std::vector<RayInterval> all;
      for (const RefCell& c : cells)
        for (const RayInterval& iv : rayCellIntervals(c, r)) {
          all.push_back(iv);
          Vec3 xi;
          ASSERT_TRUE(invertCellMap(c, r.origin + (0.5 * (iv.t0 + iv.t1)) * r.dir, xi));
          for (double t : {iv.t0, iv.t1}) {
            ASSERT_TRUE(invertCellMap(c, r.origin + t * r.dir, xi)) << "end of interval outside its cell";
            double edge = 1;
            for (int k = 0; k < 3; ++k) edge = std::min({edge, std::fabs(xi[k]), std::fabs(1 - xi[k])});
            EXPECT_LT(edge, 1e-9) << "end of interval not on the boundary";
          }
          ++checked;
        }
      std::sort(all.begin(), all.end(), [](auto& a, auto& b) { return a.t0 < b.t0; });
      for (size_t k = 1; k < all.size(); ++k) EXPECT_NEAR(all[k].t0, all[k - 1].t1, 1e-12) << "gap or overlap";
    }
  EXPECT_GT(checked, 500u);
  const CellReferenceStats st = cellReferenceStats();
  std::printf("intervals: %zu, inversions %llu, fallbacks %llu, missed crossings %llu\n", checked, st.inversions,
              st.fallbacks, st.missedCrossings);
  EXPECT_EQ(st.missedCrossings, 0u);
}

// A strongly twisted cell (its top face a saddle) that rays leave and
// re-enter: every interval ends on the boundary, its midpoint is inside, the
// gaps between are outside, and the length inside agrees with a fine
// sampling of the inside test along the ray.
TEST(CellReference, TwistedCellGivesSeveralIntervals) {
  RefCell c;
  c.type = 12;
  c.x = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1.6}, {1, 0, 0.4}, {1, 1, 1.6}, {0, 1, 0.4}};
  c.s = {0, 0, 0, 0, 0, 0, 0, 0};
  resetCellReferenceStats();
  int multiple = 0;
  for (int k = 0; k < 30; ++k) {
    // Odd rays run along the saddle's rising diagonal above its centre (two
    // intervals), even ones come from all sides.
    const double a = 0.42 * k, h = 0.75 + 0.5 * std::sin(0.7 * k);
    Vec3 from(0.5 + 2 * std::cos(a), 0.5 + 2 * std::sin(a), h + 0.3 * std::cos(1.3 * k));
    Vec3 to(0.5 + 0.3 * std::sin(0.9 * k), 0.5 + 0.3 * std::cos(1.1 * k), h);
    if (k % 2) {
      const Vec3 u = normalize(Vec3(1, 1, 0.05 * std::sin(1.0 * k))), v = Vec3(0.7071, -0.7071, 0);
      to = Vec3(0.5, 0.5, 1.15 + 0.06 * (k % 5)) + (0.15 * std::sin(1.7 * k)) * v;
      from = to - 2.0 * u;
    }
    const Ray ray{from, normalize(to - from)};
    const std::vector<RayInterval> ivs = rayCellIntervals(c, ray);
    multiple += ivs.size() > 1;
    double inside = 0;
    Vec3 xi;
    for (size_t i = 0; i < ivs.size(); ++i) {
      inside += ivs[i].t1 - ivs[i].t0;
      EXPECT_TRUE(invertCellMap(c, ray.origin + (0.5 * (ivs[i].t0 + ivs[i].t1)) * ray.dir, xi));
      if (i > 0) {
        EXPECT_FALSE(invertCellMap(c, ray.origin + (0.5 * (ivs[i - 1].t1 + ivs[i].t0)) * ray.dir, xi));
      }
      for (double t : {ivs[i].t0, ivs[i].t1}) {
        ASSERT_TRUE(invertCellMap(c, ray.origin + t * ray.dir, xi));
        double edge = 1;
        for (int q = 0; q < 3; ++q) edge = std::min({edge, std::fabs(xi[q]), std::fabs(1 - xi[q])});
        EXPECT_LT(edge, 1e-9);
      }
    }
    // Midpoint sampling of the inside test over the ray's span near the cell.
    const int n = 800;
    const double t0 = 0.5, t1 = 4.5, dt = (t1 - t0) / n;
    double sampled = 0;
    for (int i = 0; i < n; ++i) sampled += invertCellMap(c, ray.origin + (t0 + (i + 0.5) * dt) * ray.dir, xi) ? dt : 0;
    EXPECT_NEAR(inside, sampled, 2 * dt * double(2 * ivs.size() + 1)) << "ray " << k;
  }
  std::printf("%d of 30 rays in several intervals\n", multiple);
  EXPECT_GT(multiple, 3) << "too few rays crossed the saddle twice";
  EXPECT_EQ(cellReferenceStats().missedCrossings, 0u);
}

// The scenes are conforming meshes of valid cells: every face (by its node
// ids) belongs to one cell (boundary) or two (interior), the hexahedra's
// quads shared with pyramids included; and along rays no two cells overlap.
TEST(CellReference, ScenesAreConforming) {
  static const std::vector<std::vector<int>> faces10 = {{0, 1, 3}, {1, 2, 3}, {2, 0, 3}, {0, 2, 1}},
                                             faces11 = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}},
                                             faces12 = {{0, 4, 7, 3}, {1, 2, 6, 5}, {0, 1, 5, 4}, {3, 7, 6, 2}, {0, 3, 2, 1}, {4, 5, 6, 7}},
                                             faces13 = {{0, 1, 2}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}},
                                             faces14 = {{0, 1, 2, 3}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  for (const UnstructuredGrid& g : {shearedHexGrid(3), voxelGrid(3), curvedHexGrid(3), wedgeLayer(3, 2, true),
                                    pyramidLayer(3, 2, true), hybridMesh(4, true), subdivideHexes(curvedHexGrid(2))}) {
    std::map<std::vector<int64_t>, int> count;
    size_t shared = 0;
    for (size_t c = 0; c < g.cellCount(); ++c) {
      const int type = g.types[c];
      const auto& fl = type == 10 ? faces10 : type == 11 ? faces11 : type == 12 ? faces12 : type == 13 ? faces13 : faces14;
      for (const auto& f : fl) {
        std::vector<int64_t> key;
        for (int k : f) key.push_back(g.connectivity[size_t(g.offsets[c] + k)]);
        std::sort(key.begin(), key.end());
        if (++count[key] == 2) ++shared;
      }
    }
    for (const auto& [key, n] : count) EXPECT_LE(n, 2) << g.source << ": a face in more than two cells";
    EXPECT_GT(shared, g.cellCount()) << g.source << ": too few shared faces";
    const std::vector<RefCell> cells = refCellsFromGrid(g, "field");
    const Camera cam = presetCamera("iso", gridBounds(g), false);
    for (int y = 1; y < 20; y += 2)
      for (int x = 1; x < 20; x += 2) {
        const Ray ray = pixelRay(cam, 20, 20, x, y);
        std::vector<RayInterval> all;
        for (const RefCell& c : cells)
          for (const RayInterval& iv : rayCellIntervals(c, ray)) all.push_back(iv);
        std::sort(all.begin(), all.end(), [](auto& a, auto& b) { return a.t0 < b.t0; });
        for (size_t k = 1; k < all.size(); ++k) EXPECT_GE(all[k].t0, all[k - 1].t1 - 1e-12) << g.source << ": cells overlap";
      }
  }
}

// Every test scene renders visibly without the reference's safety nets (no
// lost crossing, no piece cut at the depth limit); the time is printed only.
TEST(CellReference, ScenesNeedNoSafetyNets) {
  const TransferFunction tf = sceneTf(true);
  for (const UnstructuredGrid& g : {shearedHexGrid(5), curvedHexGrid(5), voxelGrid(4), wedgeLayer(4, 3, true),
                                    pyramidLayer(4, 2, true), hybridMesh(4, true)}) {
    const std::vector<RefCell> cells = refCellsFromGrid(g, "field");
    resetCellReferenceStats();
    Timer timer;
    const Image img = referenceRenderCells(cells, presetCamera("iso", gridBounds(g), false), tf, 48, 48);
    const CellReferenceStats st = cellReferenceStats();
    const double alpha = maxAlpha(img);
    std::printf("%s: %zu cells, 48x48 in %.2f s; max alpha %.3f; inversions %llu, fallbacks %llu, missed %llu, "
                "depth-limited %llu\n",
                g.source.c_str(), cells.size(), timer.seconds(), alpha, st.inversions, st.fallbacks,
                st.missedCrossings, st.depthLimited);
    EXPECT_GT(alpha, 0.2) << g.source << ": the scene should be visible";
    EXPECT_EQ(st.depthLimited, 0u) << g.source;
    EXPECT_EQ(st.missedCrossings, 0u) << g.source;
    EXPECT_EQ(st.overlaps, 0u) << g.source;
  }
}

}  // namespace
}  // namespace tetvr::test
