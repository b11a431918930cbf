// Times the collective read of one mesh file under mpiexec (readMeshShare,
// as `tetvr render` reads it) and reports every rank's peak memory: a
// one-piece .vtu with binary arrays is read in shares by every rank
// (docs/parallel.md), any other file by rank 0. bench/coop_read.sh runs it
// at P = 1 and P = 4. Rank 0 prints, once every rank has read:
//   ranks=<P> read_s=<wall seconds, slowest rank> cpu_s=<CPU seconds, all ranks> cells=<tetrahedra and native cells, all ranks>
//   rank=<r> read_s=<s> cpu_s=<s> cells=<n> points=<n> peak_bytes=<VmHWM> before_bytes=<VmRSS before reading>   (one line per rank)
#include <mpi.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "process_stats.hpp"
#include "tetvr/mesh_share.hpp"
#include "tetvr/mpi.hpp"

using bench::cpuSeconds;
using bench::statusBytes;

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
  int rc = 0;
  {
    auto t = tetvr::makeMpiTransport(MPI_COMM_WORLD);
    if (argc != 2) {
      if (t->rank() == 0) std::fprintf(stderr, "usage: mpiexec -n P %s MESH\n", argv[0]);
      rc = 2;
    } else {
      try {
        const double before = double(statusBytes("VmRSS:"));
        t->barrier();
        const double t0 = t->wtime(), c0 = cpuSeconds();
        tetvr::MeshShare share = tetvr::readMeshShare(argv[1], tetvr::ReadOptions{}, *t);
        const double mine = t->wtime() - t0;
        double row[6] = {mine, double(share.mesh.cells.size()), double(share.mesh.nodes.size()), double(statusBytes("VmHWM:")), before,
                         cpuSeconds() - c0};
        std::vector<double> all = t->gather(row, 0);
        double slowest = mine, sums[2] = {row[1], row[5]};
        t->allreduceMax(std::span<double>(&slowest, 1));
        t->allreduceSum(sums);
        if (t->rank() == 0) {
          std::printf("ranks=%d read_s=%.3f cpu_s=%.3f cells=%.0f\n", t->size(), slowest, sums[1], sums[0]);
          if (!share.note.empty()) std::printf("note: %s\n", share.note.c_str());
          for (int r = 0; r < t->size(); ++r) {
            const double* x = all.data() + 6 * r;
            std::printf("rank=%d read_s=%.3f cpu_s=%.3f cells=%.0f points=%.0f peak_bytes=%.0f before_bytes=%.0f\n", r, x[0],
                        x[5], x[1], x[2], x[3], x[4]);
          }
        }
      } catch (const std::exception& e) {
        if (t->rank() == 0) std::fprintf(stderr, "coop_read: %s\n", e.what());
        rc = 1;
      }
    }
  }
  MPI_Finalize();
  return rc;
}
