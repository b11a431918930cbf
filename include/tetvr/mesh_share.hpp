// Reading a mesh file collectively: each rank gets its share. A .pvtu's
// pieces (or a multi-piece .vtu's) are divided among the ranks in contiguous
// runs and each rank reads only its own; a one-piece .vtu with binary
// arrays (appended or inline, raw or zlib) is read cooperatively: each rank
// decodes its share of the cells and the blocks of the points they use. So
// no rank ever holds the whole mesh. Any other file (legacy .vtk, an ascii
// .vtu, .off, PLOT3D) is read by rank 0 alone, and the renderer then
// scatters it round robin; `note` then says so (docs/parallel.md, "Reading
// under mpiexec").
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
  std::string note;                 // for the user, the same on every rank: why rank 0 read it alone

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

// Every file reading `paths` opens: each path, a .pvd's data sets and a
// .pvtu's pieces (for the outputs' overwrite check, tetvr/output_guard.hpp).
// An index that cannot be read adds only itself (its reader reports why).
std::vector<std::string> inputFilesOf(const std::vector<std::string>& paths);

// The steps of a time series read one after another (collective). The first
// fixes the field (the one asked for, else the one it resolved to) and the
// mesh; each later step is read with that field (a step lacking it is an
// error naming the step and the field) and must hold the same mesh as the
// first on every rank: the same pieces, point count, coordinates, global ids
// and cells, since its values are applied to the renderer's mesh by point
// index (docs/formats.md). Otherwise: a SharedInputError naming both steps
// and what differs.
class SeriesReader {
 public:
  SeriesReader(ReadOptions options, Transport& transport) : m_options(std::move(options)), m_t(transport) {}
  // `q`: the step's PLOT3D solution file (a PLOT3D grid's series), or none.
  MeshShare read(const std::string& path, const std::string& q = "");
  size_t steps() const { return m_steps; }

 private:
  struct Shape {
    uint64_t pieces = 0, nodes = 0, cells = 0, points = 0, connectivity = 0, ids = 0;
  };
  static Shape shapeOf(const MeshShare& s);
  ReadOptions m_options;
  Transport& m_t;
  std::string m_first;
  Shape m_shape;
  size_t m_steps = 0;
};

}  // namespace tetvr
