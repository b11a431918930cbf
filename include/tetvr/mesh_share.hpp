// Reading a mesh file collectively: each rank gets its share. A .pvtu's
// pieces (or a multi-piece .vtu's) are divided among the ranks in contiguous
// runs and each rank reads only its own, so no rank ever holds the whole
// mesh; any other file is read by rank 0 alone (and the renderer then
// scatters it round robin).
#pragma once
#include <string>
#include <vector>

#include "tetvr/mesh.hpp"
#include "tetvr/mesh_part.hpp"
#include "tetvr/transport.hpp"

namespace tetvr {

struct MeshShare {
  std::string path;
  TetMesh mesh;                     // this rank's tetrahedra (may be empty)
  std::vector<uint64_t> globalIds;  // per node, when the file carries global point ids
  NodeOrder order = NodeOrder::PointIndex;
  Distribution distribution = Distribution::RoundRobin;  // what suits this file
  TetrahedralizeReport report;      // this rank's pieces
  size_t pieces = 0;                // pieces this rank read (0 or 1 for a plain file)
  std::vector<UnstructuredGrid> grids;  // kept when asked (for other fields of the same mesh)

  // Views of the above for the Renderer (valid while this share lives).
  MeshPart part() const;
  // This rank's values of another field of the same mesh (needs the grids).
  TetMesh field(const TetrahedralizeOptions& options) const;
};

struct ReadOptions {
  TetrahedralizeOptions tetrahedralize;
  bool keepGrids = false;  // keep the parsed grids for MeshShare::field
  std::string q;           // a PLOT3D solution file: the path is then its grid (readPlot3d)
};

// Collective. Throws InputError on every rank, naming the file (the piece)
// and what is wrong, if any rank's read fails.
MeshShare readMeshShare(const std::string& path, const ReadOptions& options, Transport& transport);

// The files of a series: each argument, with a .pvd collection replaced by
// its data sets in time-step order.
std::vector<std::string> seriesFiles(const std::vector<std::string>& args);

}  // namespace tetvr
