// A mock simulation that renders in situ with tetvr.
//
// The simulation owns a slab decomposition of a box of tetrahedra (each rank
// its own slab, with the interface points duplicated, no global ids), runs on
// a sub-communicator of its own (the other world ranks could be an analysis
// code), advances a travelling wave for a few steps and renders each step
// with the same renderer: setScalars hands it the new values without moving
// a cell or rebuilding the k-d tree.
//
//   mpiexec -n 4 ./insitu [steps] [out-prefix]
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tetvr/mpi.hpp"
#include "tetvr/renderer.hpp"

namespace {

// The simulation's own mesh: n x n x (n / P) cubes of its slab, six tets each.
struct Slab {
  std::vector<double> xyz;     // x y z per point
  std::vector<int32_t> tets;   // 4 point indices per tetrahedron
  std::vector<double> field;   // one value per point
};

Slab makeSlab(int n, int rank, int ranks) {
  Slab s;
  const int z0 = n * rank / ranks, z1 = n * (rank + 1) / ranks;
  auto id = [&](int i, int j, int k) { return int32_t((k - z0) * (n + 1) * (n + 1) + j * (n + 1) + i); };
  for (int k = z0; k <= z1; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) s.xyz.insert(s.xyz.end(), {double(i) / n, double(j) / n, double(k) / n});
  static const int kKuhn[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  for (int k = z0; k < z1; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        int32_t c[8];
        for (int b = 0; b < 8; ++b) c[b] = id(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
        for (auto& t : kKuhn) s.tets.insert(s.tets.end(), {c[t[0]], c[t[1]], c[t[2]], c[t[3]]});
      }
  s.field.resize(s.xyz.size() / 3);
  return s;
}

void advance(Slab& s, double t) {
  for (size_t p = 0; p < s.field.size(); ++p) {
    const double x = s.xyz[3 * p], y = s.xyz[3 * p + 1], z = s.xyz[3 * p + 2];
    const double r = std::sqrt((x - 0.5) * (x - 0.5) + (y - 0.5) * (y - 0.5) + (z - 0.5) * (z - 0.5));
    s.field[p] = std::exp(-40 * (r - 0.1 - 0.25 * t) * (r - 0.1 - 0.25 * t));
  }
}

}  // namespace

int main(int argc, char** argv) {
  int provided = 0;  // the renderer's threads each call MPI: ask for MPI_THREAD_MULTIPLE
  MPI_Init_thread(&argc, &argv, MPI_THREAD_MULTIPLE, &provided);
  const int steps = argc > 1 ? std::atoi(argv[1]) : 3;
  const std::string prefix = argc > 2 ? argv[2] : "insitu";
  int world = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &world);
  // The simulation's communicator: here all ranks, split off as a real code would.
  MPI_Comm sim;
  MPI_Comm_split(MPI_COMM_WORLD, 0, world, &sim);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(sim, &rank);
  MPI_Comm_size(sim, &ranks);
  int code = 0;
  try {
    Slab slab = makeSlab(24, rank, ranks);
    advance(slab, 0);
    tetvr::MeshPart part;  // views of the simulation's arrays: nothing is copied here
    part.points = tetvr::ArrayView::of<double>(slab.xyz, 3);
    part.tets = tetvr::ArrayView::of<int32_t>(slab.tets, 4);
    part.pointScalars = tetvr::ArrayView::of<double>(slab.field);
    part.field = "wave";
    tetvr::RenderOptions options;
    options.width = 256, options.height = 256;
    auto transport = tetvr::makeMpiTransport(sim);
    tetvr::Renderer renderer(part, options, transport.get());  // keeps the simulation's slabs
    const tetvr::Camera camera = tetvr::presetCamera("iso", renderer.bounds(), false);
    tetvr::TransferFunction tf = tetvr::defaultTransferFunction(0, 1, renderer.bounds().diagonal());
    tf.opacity = {{0, 0}, {0.3, 0.05}, {1, 0.9}};
    for (int step = 0; step < steps; ++step) {
      if (step > 0) {
        advance(slab, double(step) / steps);
        tetvr::MeshPart values;
        values.pointScalars = tetvr::ArrayView::of<double>(slab.field);
        values.field = "wave";
        renderer.setScalars(values);
      }
      tetvr::FrameStats stats;
      tetvr::Image img = renderer.render(camera, tf, &stats);
      if (rank == 0) {
        char name[256];
        std::snprintf(name, sizeof name, "%s_%03d.png", prefix.c_str(), step);
        tetvr::writePng(name, img, tf.background);
        double cover = 0;
        for (size_t i = 3; i < img.rgba.size(); i += 4) cover += img.rgba[i] > 0.01;
        std::printf("step %d: %s, %.3f s, %llu segments, %.0f%% of pixels covered\n", step, name, stats.seconds,
                    static_cast<unsigned long long>(stats.totalSegments), 100.0 * cover / (img.width * img.height));
        if (cover == 0) code = 1;  // the wave must show
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "insitu: rank %d: %s\n", rank, e.what());
    code = 2;
  }
  MPI_Comm_free(&sim);
  MPI_Finalize();
  return code;
}
