// Cooperative reading of one .vtu by every rank (docs/parallel.md): each
// rank reads a contiguous share of the cells and the points they use,
// decoding only the blocks that hold them, so no rank holds the whole mesh.
// The points keep their index in the file as their global id, so the
// ranks' cells meet exactly as in a one-process read.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "tetvr/mesh.hpp"

namespace tetvr::mesh {

// What a .vtu's header says about reading it in shares.
struct VtuLayout {
  int pieces = 0;
  bool shareable = false;  // every array binary: appended (raw or base64) or inline base64, compressed or not
  std::string why;         // why not, when not
};
// Parses the header only (the bulk is not touched). Throws InputError.
VtuLayout probeVtu(const std::string& path);

struct VtuShare {
  UnstructuredGrid grid;      // the share's cells and the points they use, in file order
  std::vector<uint64_t> ids;  // each point's index in the file (increasing)
  uint64_t firstCell = 0;     // the share's first cell in the file
  uint64_t cells = 0, points = 0;  // the file's counts
};
// Share `part` of `parts` of a one-piece file: cells [N part / parts,
// N (part + 1) / parts). Not collective: every rank calls it for its own
// part. Throws InputError naming the file, with the file's cell and point
// numbers.
VtuShare readVtuShare(const std::string& path, int part, int parts);

}  // namespace tetvr::mesh

namespace tetvr {
struct MeshShare;
struct ReadOptions;
class Transport;
namespace mesh {
// Collective: every rank reads its share of a one-piece .vtu (readVtuShare)
// and tetrahedralizes it; with cellToPoint, cell arrays are averaged onto
// the points across the ranks, each point's sum taken in file order as in
// one process. Errors: a SharedInputError on every rank naming the file
// (and the first failing rank, when only some ranks met it).
void readSharedVtu(MeshShare& share, const std::string& path, const ReadOptions& options, Transport& transport);
}  // namespace mesh
}  // namespace tetvr
