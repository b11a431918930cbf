// Two renderers at once on two disjoint sub-communicators of one job (as a
// simulation would split its ranks), each on the caller's communicator:
// even world ranks render the wing, odd ranks Oxygen Post's small cousin,
// with each rank holding its own slab of cells (no rank 0 read). Each
// sub-communicator's image must equal its own single-process image within
// 1e-6, and tetvr's messages must not disturb the caller's on the parent.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <iostream>

#include "mpi/mpi_gtest_main.hpp"
#include "reference/reference_integrator.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/mpi.hpp"
#include "tetvr/renderer.hpp"

using namespace tetvr;

TEST(SubCommunicators, TwoRenderersAtOnceEachEqualToItsSingleProcessImage) {
  Transport& w = test::world();
  const int world = w.rank(), P = w.size();
  const int colour = world % 2;
  MPI_Comm sub;
  MPI_Comm_split(MPI_COMM_WORLD, colour, world, &sub);
  int me = 0, n = 1;
  MPI_Comm_rank(sub, &me);
  MPI_Comm_size(sub, &n);
  // The caller's own message in flight on the parent while tetvr renders.
  int token = world, got = -1;
  MPI_Request mine[2];
  MPI_Irecv(&got, 1, MPI_INT, (world + P - 1) % P, 0, MPI_COMM_WORLD, &mine[0]);
  MPI_Isend(&token, 1, MPI_INT, (world + 1) % P, 0, MPI_COMM_WORLD, &mine[1]);

  const TetMesh mesh = colour == 0 ? generateWing(15000)
                                   : loadTetMesh(std::string(TETVR_DATA) + "/vtk_post_small/post.vtk", {});
  // This rank's slab of cells, with the points they use (global ids given).
  std::vector<std::pair<float, uint32_t>> order;
  for (uint32_t c = 0; c < mesh.cells.size(); ++c) order.push_back({mesh.nodes[mesh.cells[c].v[0]].z, c});
  std::sort(order.begin(), order.end());
  std::vector<float> xyz, s;
  std::vector<int64_t> tets, ids;
  std::vector<int64_t> local(mesh.nodes.size(), -1);
  for (size_t i = order.size() * size_t(me) / size_t(n); i < order.size() * size_t(me + 1) / size_t(n); ++i)
    for (uint32_t v : mesh.cells[order[i].second].v) {
      if (local[v] < 0) {
        local[v] = int64_t(ids.size());
        ids.push_back(v);
        xyz.insert(xyz.end(), {mesh.nodes[v].x, mesh.nodes[v].y, mesh.nodes[v].z});
        s.push_back(mesh.nodes[v].s);
      }
      tets.push_back(local[v]);
    }
  MeshPart part;
  part.points = ArrayView::of<float>(xyz, 3);
  part.tets = ArrayView::of<int64_t>(tets, 4);
  part.pointScalars = ArrayView::of<float>(s);
  part.globalNodeIds = ArrayView::of<int64_t>(ids);
  RenderOptions o;
  o.width = 64, o.height = 48, o.earlyTermination = 1.0;
  o.threads = 2;  // two threads per rank in each renderer, each with its own duplicate of the sub-communicator
  const Bounds b = mesh.bounds();
  TransferFunction tf = defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal());
  tf.unitDistance = b.diagonal() / 8;
  {
    auto transport = makeMpiTransport(sub);
    Renderer r(part, o, transport.get());
    EXPECT_EQ(r.setupStats().threads, 2) << r.setupStats().threadNote;
    for (const char* view : {"+x", "iso"}) {
      const Camera cam = presetCamera(view, b, view[0] == '+');
      Image img = r.render(cam, tf);
      if (me == 0) {
        Renderer serial(mesh, o);
        const ImageDiff d = diffImages(img, serial.render(cam, tf));
        EXPECT_LE(d.maxAbs, 1e-6) << "colour " << colour << " view " << view << " on " << n << " ranks";
      }
    }
  }
  MPI_Waitall(2, mine, MPI_STATUSES_IGNORE);
  EXPECT_EQ(got, (world + P - 1) % P) << "the caller's message was disturbed";
  MPI_Comm_free(&sub);
}
