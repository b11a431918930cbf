// The cooperative k-d tree of section 4 of the paper. Every rank proposes the
// local median of its cells' centroids for the region being split, along an
// axis that alternates with the level; the host averages the proposals, picks
// the next region (the one holding the most cells overall) and broadcasts, so
// every rank ends with the same regions. A cell belongs to the region holding
// its centroid; each region also knows the true bounds of its cells.
#pragma once
#include <cstdint>
#include <vector>

#include "tetvr/mesh.hpp"
#include "tetvr/transport.hpp"
#include "partition/setup_threads.hpp"

namespace tetvr::partition {

struct KdRegion {
  Bounds box;          // the cut box (the k-d cell)
  Bounds cellBounds;   // the true bounds of its cells, agreed by all ranks
  uint32_t begin = 0, end = 0;  // this rank's cells, after reordering
  double globalCells = 0;
  int level = 0;
  uint32_t placeWidth = 0;  // the range of cellPlace values in this region (several ranks)
};

struct KdNode {
  int axis = -1;     // -1: leaf
  double cut = 0;
  int child[2] = {-1, -1};
  int region = -1;   // leaf: index into regions
};

class KdTree {
 public:
  std::vector<KdNode> nodes;     // nodes[0] is the root
  std::vector<KdRegion> regions;
  // With several ranks: each of this rank's cells (after reordering), its
  // place in its region's serial visiting order (global cell id order), as
  // (id - the region's smallest id) s, s <= 1 chosen so the widths of all
  // regions sum below 2^31. It orders the merge (render/ordered_merge.hpp):
  // only the cost depends on it, never the image. Empty on one rank.
  std::vector<uint32_t> cellPlace;
  // Each cell's index before the reordering (for new cell values).
  std::vector<uint32_t> cellOrder;
  // Front-to-back order of the regions for a camera at `eye` (perspective) or
  // looking along `dir` (orthographic).
  std::vector<int> viewOrder(const Vec3& eye, const Vec3& dir, bool parallel) const;
  // A hash of the structure (cuts, boxes, counts) to check all ranks agree.
  uint64_t hash() const;
};

// Each local cell's global id (the serial visiting order), increasing with
// the local index: `list[c]` where given, else first + c step (step 0: the
// round-robin share, c P + rank).
struct CellIdRule {
  const std::vector<uint64_t>* list = nullptr;
  uint64_t first = 0, step = 0;
};

// Builds the tree over `mesh.cells` (this rank's cells, ids by `ids`) and
// reorders them (and their cell values) so that each region's cells are
// contiguous. `regions` >= 1. The work runs on `threads`; the tree and the
// order are the same for any thread count.
KdTree buildKdTree(TetMesh& mesh, int regions, Transport& comm, CellIdRule ids = {}, const SetupThreads& threads = {});

}  // namespace tetvr::partition
