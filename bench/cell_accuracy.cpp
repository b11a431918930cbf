// The accuracy of native cells (bench/cells.sh): each scene rendered with
// its cells' own fields (native), split into tetrahedra (--split-cells) and
// by the float64 cell reference (tests/reference/cell_reference.hpp), at the
// iso view: max abs error and PSNR of native and split against the
// reference, and of split against native (what a user of a split sees);
// and with the camera inside the mesh.
//   tetvr_cell_accuracy SIZE [BLUNTFIN_XYZ Q OXYGEN_XYZ Q COMBUSTOR_XYZ Q]
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "cell_scenes.hpp"
#include "scenes.hpp"
#include "reference/cell_reference.hpp"
#include "tetvr/renderer.hpp"

using namespace tetvr;

namespace {

Vec3 cellCentre(const UnstructuredGrid& g, size_t c) {
  Vec3 m;
  for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) m = m + g.point(size_t(g.connectivity[size_t(k)]));
  return (1.0 / double(g.offsets[c + 1] - g.offsets[c])) * m;
}

// The cells of g whose node average lies in a box of `fraction` of each side
// of g's bounds, around the cell nearest the middle of the bounds (the
// middle itself may hold no cell: the Oxygen Post's post), with the points
// they use.
UnstructuredGrid crop(const UnstructuredGrid& g, double fraction) {
  const Bounds b = test::gridBounds(g);
  const Vec3 mid = b.center();
  Vec3 centre = mid;
  double best = 1e300;
  for (size_t c = 0; c < g.cellCount(); ++c) {
    const Vec3 m = cellCentre(g, c);
    const double d = dot(m - mid, m - mid);
    if (d < best) best = d, centre = m;
  }
  Bounds box;
  for (int a = 0; a < 3; ++a) {
    const double h = 0.5 * fraction * (b.hi[a] - b.lo[a]);
    box.lo[a] = centre[a] - h, box.hi[a] = centre[a] + h;
  }
  UnstructuredGrid out;
  out.source = g.source + " (crop)";
  std::vector<int64_t> where(g.pointCount(), -1);
  std::vector<size_t> kept;
  for (size_t c = 0; c < g.cellCount(); ++c) {
    Vec3 m;
    const int64_t n = g.offsets[c + 1] - g.offsets[c];
    for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) m = m + g.point(size_t(g.connectivity[size_t(k)]));
    m = (1.0 / double(n)) * m;
    bool in = true;
    for (int a = 0; a < 3; ++a) in &= m[a] >= box.lo[a] && m[a] <= box.hi[a];
    if (!in) continue;
    kept.push_back(c);
    out.types.push_back(g.types[c]);
    for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) {
      int64_t& w = where[size_t(g.connectivity[size_t(k)])];
      if (w < 0) {
        w = int64_t(out.pointCount());
        const Vec3 p = g.point(size_t(g.connectivity[size_t(k)]));
        out.points.insert(out.points.end(), {p.x, p.y, p.z});
      }
      out.connectivity.push_back(w);
    }
    out.offsets.push_back(int64_t(out.connectivity.size()));
  }
  for (const DataArray& a : g.pointData) {
    DataArray d{a.name, a.components, std::vector<double>(out.pointCount() * size_t(a.components))};
    for (size_t i = 0; i < g.pointCount(); ++i)
      if (where[i] >= 0)
        for (int k = 0; k < a.components; ++k) d.values[size_t(where[i]) * size_t(a.components) + size_t(k)] = a.values[i * size_t(a.components) + size_t(k)];
    out.pointData.push_back(std::move(d));
  }
  return out;
}

void report(const std::string& name, UnstructuredGrid g, const std::string& field, int size, bool inside = false) {
  for (double& x : g.points) x = double(float(x));
  for (auto& a : g.pointData)
    for (double& v : a.values) v = double(float(v));
  TetMesh mesh = tetrahedralize(g, {field, false});
  const Bounds b = mesh.bounds();
  TransferFunction tf = defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal());
  const double w = mesh.scalarMax - mesh.scalarMin, lo = mesh.scalarMin;
  tf.opacity = {{lo, 0.05}, {lo + 0.3 * w, 0.3}, {lo + 0.45 * w, 0.9}, {lo + 0.6 * w, 0.2}, {lo + w, 0.7}};
  tf.unitDistance = b.diagonal() / 5.0;
  const Camera cam = inside ? test::insideCamera(b) : presetCamera("iso", b, false);
  RenderOptions o;
  o.width = o.height = size, o.earlyTermination = 1.0;
  const Image native = Renderer(mesh, o).render(cam, tf);
  o.splitCells = true;
  const Image split = Renderer(mesh, o).render(cam, tf);
  const Image ref = test::referenceRenderCells(test::refCellsFromGrid(g, field), cam, tf, size, size);
  const ImageDiff n = diffImages(native, ref), s = diffImages(split, ref), sn = diffImages(split, native);
  std::printf("%-22s %7zu cells | native vs ref: max %.2e, %6.1f dB | split vs ref: max %.2e, %6.1f dB | split vs native: %6.1f dB\n",
              name.c_str(), g.cellCount(), n.maxAbs, n.psnr, s.maxAbs, s.psnr, sn.psnr);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const int size = argc > 1 ? std::atoi(argv[1]) : 64;
    report("sheared hexahedra", test::shearedHexGrid(6), "field", size);
    report("curved hexahedra", test::curvedHexGrid(6, 0.09), "field", size);
    report("curved wedges", test::wedgeLayer(4, 3, true), "field", size);
    report("curved pyramids", test::pyramidLayer(4, 2, true), "field", size);
    report("hybrid (hex, pyr, tet)", test::hybridMesh(4, true), "field", size);
    // The camera inside the mesh (cells clipped at the near plane).
    report("curved hex, inside", test::curvedHexGrid(6, 0.09), "field", size, true);
    report("hybrid, inside", test::hybridMesh(4, true), "field", size, true);
    const char* names[3] = {"Blunt Fin (crop)", "Oxygen Post (crop)", "Combustor (crop)"};
    const double fraction[3] = {0.3, 0.3, 0.3};
    for (int i = 0; i < 3 && argc > 3 + 2 * i; ++i) {
      // A crop of at most TETVR_CROP_CELLS (400) cells, so the reference
      // takes seconds to minutes.
      const char* env = std::getenv("TETVR_CROP_CELLS");
      const size_t most = env && std::atoi(env) > 0 ? size_t(std::atoi(env)) : 400;
      const UnstructuredGrid g = readPlot3d(argv[2 + 2 * i], argv[3 + 2 * i]);
      double f = fraction[i];
      UnstructuredGrid c = crop(g, f);
      while (c.cellCount() > most) c = crop(g, f *= 0.8);
      report(names[i], c, i == 1 ? "VelocityMagnitude" : "Density", size);  // (the post's Density is constant)
    }
  } catch (const std::exception& e) {
    std::cerr << "tetvr_cell_accuracy: " << e.what() << "\n";
    return 1;
  }
}
