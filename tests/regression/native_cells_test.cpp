// Native cells (hexahedra, voxels, wedges, pyramids, hybrids with
// tetrahedra) against the independent float64 reference of their own fields
// (tests/reference/cell_reference.hpp): every image within 1e-5; a field
// linear in x gives the tetrahedral image; a cell cut into 8 carrying its own
// field gives the same image; a convex hexahedral mesh merges into one run per
// pixel; the same bits for any thread count, rank count and SIMD path.
#include <gtest/gtest.h>

#include <mutex>

#include "cell_scenes.hpp"
#include "scenes.hpp"
#include "comm/local_transport.hpp"
#include "reference/cell_reference.hpp"
#include "reference/reference_integrator.hpp"
#include "tetvr/renderer.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

TransferFunction sceneTf(double lo, double hi, double diag) {
  TransferFunction tf = defaultTransferFunction(lo, hi, diag);
  const double w = hi - lo;
  tf.opacity = {{lo, 0.05}, {lo + 0.3 * w, 0.3}, {lo + 0.45 * w, 0.9}, {lo + 0.6 * w, 0.2}, {hi, 0.7}};
  tf.unitDistance = diag / 5.0;
  return tf;
}

RenderOptions options(int W, int H, int threads = 1) {
  RenderOptions o;
  o.width = W, o.height = H, o.regions = 8, o.threads = threads;
  o.earlyTermination = 1.0;
  return o;
}

// The grid as the renderer's mesh (native cells) and as the reference's cells,
// the latter from the float positions and values the renderer uses.
struct Scene {
  std::string name;
  UnstructuredGrid grid;
  TetMesh mesh;
  std::vector<test::RefCell> cells;
  Bounds bounds;
  TransferFunction tf;
  explicit Scene(std::string n, UnstructuredGrid g, const std::string& field = "field")
      : name(std::move(n)), grid(std::move(g)) {
    for (double& x : grid.points) x = double(float(x));
    for (auto& a : grid.pointData)
      for (double& v : a.values) v = double(float(v));
    mesh = tetrahedralize(grid, {field, false});
    cells = test::refCellsFromGrid(grid, field);
    bounds = mesh.bounds();
    tf = sceneTf(mesh.scalarMin, mesh.scalarMax, bounds.diagonal());
  }
};

struct View {
  const char* name;
  bool parallel;
};
constexpr View kViews[] = {{"iso", false}, {"+x", true}, {"-y", false}, {"+z", true}};

void compareWithReference(const Scene& s, int W, int H, double maxAbs = 1e-5) {
  for (const View& v : kViews) {
    const Camera cam = presetCamera(v.name, s.bounds, v.parallel);
    Renderer r(s.mesh, options(W, H));
    const Image got = r.render(cam, s.tf);
    const Image want = test::referenceRenderCells(s.cells, cam, s.tf, W, H);
    double cover = 0;
    for (size_t i = 3; i < want.rgba.size(); i += 4) cover += want.rgba[i] > 0.01;
    EXPECT_GT(cover, 0.05 * W * H) << s.name << ": the scene should cover the image";
    const std::string name = s.name + "." + v.name + (v.parallel ? ".ortho" : ".persp");
    auto d = test::expectImagesClose(got, want, name, maxAbs, 100.0);
    std::cout << name << ": max " << d.maxAbs << ", mean " << d.meanAbs << ", PSNR " << d.psnr << " dB\n";
  }
}

}  // namespace

TEST(NativeCells, ParallelepipedsMatchTheReference) { compareWithReference(Scene("sheared", test::shearedHexGrid(4)), 48, 40); }
TEST(NativeCells, VoxelsMatchTheReference) { compareWithReference(Scene("voxels", test::voxelGrid(4)), 40, 40); }
TEST(NativeCells, CurvedHexahedraMatchTheReference) {
  compareWithReference(Scene("curved", test::curvedHexGrid(4, 0.09)), 48, 40);
}
TEST(NativeCells, WedgesMatchTheReference) { compareWithReference(Scene("wedges", test::wedgeLayer(3, 2, true)), 40, 40); }
TEST(NativeCells, PyramidsMatchTheReference) { compareWithReference(Scene("pyramids", test::pyramidLayer(3, 2, true)), 40, 40); }
// (Its tetrahedra take the tetrahedral path, whose bound against the float64
// reference is 5e-5: tests/regression/reference_test.cpp.)
TEST(NativeCells, HybridMeshMatchesTheReference) {
  compareWithReference(Scene("hybrid", test::hybridMesh(3, true)), 40, 40, 5e-5);
}

// The camera inside the mesh: cells crossing the near plane take the clipped
// path (faces with a node behind the plane solved in floating point, a ray
// with an odd number of crossings starting at the near plane). Curved
// hexahedra (perspective, and orthographic: the camera plane cuts the mesh),
// curved wedges and pyramids, and the hybrid mesh of hexahedra, pyramids and
// tetrahedra. (Measured: within 6e-7.)
TEST(NativeCells, CameraInsideMatchesTheReference) {
  Scene scenes[] = {Scene("curved.inside", test::curvedHexGrid(4, 0.09)), Scene("wedges.inside", test::wedgeLayer(3, 2, true)),
                    Scene("pyramids.inside", test::pyramidLayer(3, 2, true)), Scene("hybrid.inside", test::hybridMesh(3, true))};
  for (const Scene& s : scenes) {
    for (bool parallel : {false, true}) {
      if (parallel && s.name != "curved.inside") continue;
      Camera cam = test::insideCamera(s.bounds);
      cam.parallel = parallel;
      cam.parallelScale = 0.3 * s.bounds.diagonal();
      constexpr int W = 48, H = 40;
      Renderer r(s.mesh, options(W, H));
      FrameStats st;
      const Image got = r.render(cam, s.tf, &st);
      const std::string name = s.name + (parallel ? ".ortho" : ".persp");
      EXPECT_GT(st.clippedCells, 0u) << name << ": some cells should cross the near plane";
      const Image want = test::referenceRenderCells(s.cells, cam, s.tf, W, H);
      double cover = 0;
      for (size_t i = 3; i < want.rgba.size(); i += 4) cover += want.rgba[i] > 0.01;
      EXPECT_GT(cover, 0.5 * W * H) << name << ": the mesh should fill most of the image";
      auto d = test::expectImagesClose(got, want, name, 1e-5, 100.0);
      std::cout << name << ": max " << d.maxAbs << ", mean " << d.meanAbs << ", PSNR " << d.psnr << " dB, "
                << st.clippedCells << " cells clipped\n";
    }
  }
}

TEST(NativeCells, CellDataMatchesTheReference) {
  Scene s("curved.cells", test::curvedHexGrid(4, 0.09));
  s.mesh = tetrahedralize(s.grid, {"cellfield", false});
  std::vector<double> values = test::cellValuesFromGrid(s.grid, "cellfield");
  for (double& v : values) v = double(float(v));
  s.tf = sceneTf(s.mesh.scalarMin, s.mesh.scalarMax, s.bounds.diagonal());
  for (const View& v : kViews) {
    const Camera cam = presetCamera(v.name, s.bounds, v.parallel);
    Renderer r(s.mesh, options(40, 40));
    const Image want = test::referenceRenderCells(s.cells, values, cam, s.tf, 40, 40);
    test::expectImagesClose(r.render(cam, s.tf), want, std::string("cells.") + v.name, 1e-5, 100.0);
  }
}

// A field linear in x is linear in every cell, whatever its shape: a mesh of
// parallelepipeds (planar faces) gives the image of its split into
// tetrahedra, checked against the tetrahedral float64 reference.
TEST(NativeCells, LinearFieldGivesTheTetrahedralImage) {
  Scene s("sheared.linear", test::shearedHexGrid(4));
  for (size_t i = 0; i < s.mesh.nodes.size(); ++i) s.mesh.nodes[i].s = 0.5f + 0.75f * s.mesh.nodes[i].x;
  s.mesh.scalarMin = 1e300, s.mesh.scalarMax = -1e300;
  for (const Node& n : s.mesh.nodes) s.mesh.scalarMin = std::min(s.mesh.scalarMin, double(n.s)), s.mesh.scalarMax = std::max(s.mesh.scalarMax, double(n.s));
  s.tf = sceneTf(s.mesh.scalarMin, s.mesh.scalarMax, s.bounds.diagonal());
  RenderOptions o = options(48, 40);
  RenderOptions split = o;
  split.splitCells = true;
  TetMesh tets = tetrahedralize(s.grid, {"field", false, false, true});
  for (size_t i = 0; i < tets.nodes.size(); ++i) tets.nodes[i].s = 0.5f + 0.75f * tets.nodes[i].x;
  for (const View& v : kViews) {
    const Camera cam = presetCamera(v.name, s.bounds, v.parallel);
    const Image native = Renderer(s.mesh, o).render(cam, s.tf);
    const Image want = test::referenceRender(tets, cam, s.tf, 48, 40);
    test::expectImagesClose(native, want, std::string("linear.") + v.name, 1e-5, 100.0);
    test::expectImagesClose(Renderer(s.mesh, split).render(cam, s.tf), want, std::string("linear.split.") + v.name, 1e-5,
                            100.0);
  }
}

// The subdivision check: each curved hexahedron cut into 8 carrying its own
// trilinear field is the same volume with the same field: its image is the
// reference image of the coarse cells.
TEST(NativeCells, SubdividedCellsGiveTheSameImage) {
  Scene coarse("curved", test::curvedHexGrid(3, 0.09));
  Scene fine("curved.x8", test::subdivideHexes(test::curvedHexGrid(3, 0.09)));
  for (const View& v : kViews) {
    const Camera cam = presetCamera(v.name, coarse.bounds, v.parallel);
    const Image want = test::referenceRenderCells(coarse.cells, cam, coarse.tf, 40, 40);
    const Image b = Renderer(fine.mesh, options(40, 40)).render(cam, coarse.tf);
    auto d = test::expectImagesClose(b, want, std::string("subdivided.") + v.name, 1e-5, 100.0);
    std::cout << "subdivided." << v.name << ": max " << d.maxAbs << "\n";
  }
}

// Watertight: in a convex mesh of hexahedra every pixel's segments merge into
// one run, so the runs left to composite are the pixels covered.
TEST(NativeCells, ConvexHexMeshMergesToOneRunPerPixel) {
  // (Parallelepipeds and voxels: a curved grid's boundary faces are curved,
  // and rays may leave and re-enter it.)
  for (const char* kind : {"sheared", "voxels"}) {
    Scene s(kind, std::string(kind) == "sheared" ? test::shearedHexGrid(5) : test::voxelGrid(5));
    for (const View& v : kViews) {
      const Camera cam = presetCamera(v.name, s.bounds, v.parallel);
      Renderer r(s.mesh, options(64, 64));
      FrameStats st;
      const Image img = r.render(cam, s.tf, &st);
      uint64_t covered = 0;
      for (size_t i = 3; i < img.rgba.size(); i += 4) covered += img.rgba[i] > 0;
      EXPECT_GT(st.nativeSegments, 0u);
      EXPECT_EQ(st.composited, covered) << kind << "." << v.name << ": " << st.composited << " runs for " << covered
                                        << " pixels covered";
    }
  }
}

// The same bits for 1, 2 and 3 threads and every SIMD path; over 2 to 4
// ranks (in-process) the single-rank image within 1e-6 (the k-d tree's cuts,
// and so the order in which a pixel's segments merge, depend on how the cells
// are spread over the ranks: as for tetrahedra, tests/mpi).
TEST(NativeCells, SameImageOverThreadsRanksAndSimd) {
  Scene s("hybrid", test::hybridMesh(3, true));
  const Camera cam = presetCamera("iso", s.bounds, false);
  const Image base = Renderer(s.mesh, options(48, 40)).render(cam, s.tf);
  for (int threads : {2, 3}) {
    const Image img = Renderer(s.mesh, options(48, 40, threads)).render(cam, s.tf);
    EXPECT_EQ(img.rgba, base.rgba) << threads << " threads";
  }
  for (SimdPath p : availableSimdPaths()) {
    RenderOptions o = options(48, 40);
    o.simd = p;
    EXPECT_EQ(Renderer(s.mesh, o).render(cam, s.tf).rgba, base.rgba) << simdPathName(p);
  }
  for (int P : {2, 3, 4}) {
    for (Distribution dist : {Distribution::RoundRobin, Distribution::AsGiven}) {
      Image got;
      std::mutex m;
      comm::LocalGroup::run(P, [&](Transport& t) {
        // As given: each rank holds the cells c = rank (mod P) of the mesh.
        TetMesh part = s.mesh;
        if (dist == Distribution::AsGiven) {
          TetMesh mine;
          mine.nodes = s.mesh.nodes, mine.field = s.mesh.field;
          for (size_t c = 0; c < s.mesh.cells.size(); ++c)
            if (int(c % size_t(P)) == t.rank()) {
              mine.cells.push_back(s.mesh.cells[c]);
              mine.cellTypes.push_back(s.mesh.cellTypes[c]);
              mine.cellTail.push_back(s.mesh.cellTail[c]);
            }
          part = std::move(mine);
        }
        RenderOptions o = options(48, 40);
        o.distribution = t.rank() == 0 || dist == Distribution::AsGiven ? dist : dist;
        MeshPart mp = viewAsPart(part);
        if (dist == Distribution::RoundRobin && t.rank() != 0) mp = MeshPart{};  // rank 0 holds the mesh
        Renderer r(mp, o, &t);
        Image img = r.render(cam, s.tf);
        if (t.rank() == 0) {
          std::lock_guard<std::mutex> lock(m);
          got = std::move(img);
        }
      });
      double worst = 0;
      size_t at = 0;
      for (size_t i = 0; i < base.rgba.size() && i < got.rgba.size(); ++i)
        if (std::fabs(got.rgba[i] - base.rgba[i]) > worst) worst = std::fabs(got.rgba[i] - base.rgba[i]), at = i;
      ASSERT_EQ(got.rgba.size(), base.rgba.size());
      EXPECT_LE(worst, 1e-6) << P << " ranks, " << (dist == Distribution::RoundRobin ? "round robin" : "as given")
                             << ": max difference " << worst << " at pixel " << at / 4;
    }
  }
}

// Bad cells: a cell listing the wrong number of points is an error naming it.
TEST(NativeCells, WrongPointCountIsAnError) {
  UnstructuredGrid g = test::shearedHexGrid(2);
  g.connectivity.insert(g.connectivity.begin() + g.offsets[1], 0);  // cell 0: 9 points
  for (size_t c = 1; c < g.offsets.size(); ++c) ++g.offsets[c];
  try {
    tetrahedralize(g, {"field", false});
    FAIL() << "a hexahedron with 9 points was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cell 0 (hexahedron) has 9 points, needs 8"), std::string::npos) << e.what();
  }
}


