// From the caller's decomposition to the renderer's cells. Each rank's part
// is validated, its cells oriented, sent where the distribution says (kept
// in place, or round robin over the global cell order), and its nodes put in
// canonical order: sorted by global id or by exact coordinates, so that the
// scan converter's vertex order (ascending local index) is the same on every
// rank for every shared face. The route the values took is kept, so that new
// scalars (a time step, another field) reach the same nodes and cells again
// without moving any geometry.
#pragma once
#include <cstdint>
#include <vector>

#include "tetvr/mesh.hpp"
#include "tetvr/mesh_part.hpp"
#include "tetvr/transport.hpp"
#include "partition/setup_threads.hpp"

namespace tetvr::partition {

struct ScalarRoute {
  int sources = 1;  // ranks that sent this rank anything (including itself)
  bool moved = false;  // anything crossed ranks
  size_t pointCount = 0, cellCount = 0;  // the caller's part
  // The caller's local point and cell indices whose values go to each rank.
  std::vector<std::vector<uint32_t>> sendPoints, sendCells;
  // Nothing moved and no cell was skipped: this rank keeps every cell of its
  // part, in order, and sendCells[rank] is left empty (not 4 bytes a cell).
  bool allCells = false;
  // Renderer node i takes received value nodeFrom[i]; renderer cell c (before
  // the k-d reordering) takes received cell value cellFrom[c].
  std::vector<uint32_t> nodeFrom, cellFrom;
  // With split cells (RenderOptions::splitCells): each renderer cell's
  // assembled (unsplit) cell, whose value it takes. Empty otherwise.
  std::vector<uint32_t> cellParent;
};

struct AssembleReport {
  uint64_t zeroVolume = 0;  // skipped on this rank
  uint64_t inverted = 0;    // re-oriented on this rank
  uint64_t selfIntersecting = 0;  // native cells whose Jacobian changes sign (rendered as they are)
  uint64_t bytesReceived = 0;  // node and cell records from other ranks
  // Where the time went (seconds): checking and orienting the cells,
  // sending them (round robin), putting the nodes in canonical order.
  double checkSeconds = 0, exchangeSeconds = 0, orderSeconds = 0;
  bool tookOwner = false;  // the owner's arrays became the mesh (no copy)
};

struct Assembled {
  TetMesh mesh;                   // this rank's cells, nodes in canonical order
  // Each cell's global id (the serial visiting order): cell c's is
  // idFirst + c idStep (as given: the ranks before it hold the smaller ids;
  // round robin: rank + c P), unless cellIds is given (split cells).
  std::vector<uint64_t> cellIds;
  uint64_t idFirst = 0, idStep = 1;
  ScalarRoute route;
  AssembleReport report;
};

// Collective: every rank calls it with its part. Throws InputError on every
// rank, naming the failing rank's part, if any part is invalid. `owner`,
// when given, is the tetrahedral mesh `part` views (viewAsPart): where the
// cells stay on this rank its arrays become the result's in place (its
// connectivity is never copied); otherwise it is freed as soon as the part
// has been read. It is left empty either way.
Assembled assemble(const MeshPart& part, Distribution distribution, Transport& transport,
                   const SetupThreads& threads = {}, TetMesh* owner = nullptr);

// Splits the assembled native cells into tetrahedra (RenderOptions::
// splitCells): conforming across ranks, since the nodes are in canonical
// order. Cell ids stay in the same serial order; the route learns each
// tetrahedron's parent cell.
void splitNativeCells(Assembled& a);

// Collective: sends new point (or cell) values along `route`. `mesh.nodes[i].s`
// or `mesh.cellScalars[c]` receive them; `cellOrder[c]` is the assembled index
// of the renderer's cell c (the k-d tree's reordering). Recomputes the
// global scalar range.
void routeScalars(const ScalarRoute& route, const MeshPart& values, const std::vector<uint32_t>& cellOrder,
                  TetMesh& mesh, Transport& transport);

// The global min and max of the scalars the cells use.
void globalScalarRange(TetMesh& mesh, Transport& transport, const SetupThreads& threads = {});

}  // namespace tetvr::partition
