// The mesh model. Readers produce an UnstructuredGrid (any VTK cell types, any
// named arrays); tetrahedralize() turns it into the TetMesh the renderer uses:
// 16-byte nodes carrying the chosen scalar and 16-byte positively oriented tets.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tetvr/mesh_part.hpp"
#include "tetvr/types.hpp"
#include "tetvr/vec3.hpp"

namespace tetvr {

// VTK cell type ids that tetvr understands.
enum class CellType : uint8_t {
  Vertex = 1, PolyVertex = 2, Line = 3, PolyLine = 4, Triangle = 5, TriangleStrip = 6,
  Polygon = 7, Pixel = 8, Quad = 9, Tetra = 10, Voxel = 11, Hexahedron = 12, Wedge = 13,
  Pyramid = 14, QuadraticEdge = 21, QuadraticTriangle = 22, QuadraticQuad = 23,
  QuadraticTetra = 24, QuadraticHexahedron = 25, QuadraticWedge = 26, QuadraticPyramid = 27,
  TriquadraticHexahedron = 29
};
const char* cellTypeName(int type);

struct DataArray {
  std::string name;
  int components = 1;
  std::vector<double> values;  // tuples * components
  size_t tuples() const { return components ? values.size() / size_t(components) : 0; }
};

// What a file holds, before tetrahedralization.
struct UnstructuredGrid {
  std::string source;                 // the file it came from, for messages
  std::vector<double> points;         // x y z per point
  std::vector<uint8_t> types;         // VTK cell type per cell
  std::vector<int64_t> offsets{0};    // cell c uses connectivity[offsets[c] .. offsets[c+1])
  std::vector<int64_t> connectivity;  // point ids
  std::vector<DataArray> pointData, cellData;

  size_t pointCount() const { return points.size() / 3; }
  size_t cellCount() const { return types.size(); }
  Vec3 point(size_t i) const { return {points[3 * i], points[3 * i + 1], points[3 * i + 2]}; }
  // Checks counts, indices and coordinates; throws InputError naming `source`.
  void validate() const;
};

// The renderer's mesh: nodes with one scalar, positively oriented tetrahedra.
struct TetMesh {
  std::vector<Node> nodes;
  std::vector<Cell> cells;
  // Cell data: one value per cell, rendered piecewise constant (the nodes'
  // scalars are then unused). Empty for point data.
  std::vector<float> cellScalars;
  std::string field;           // name of the scalar in Node::s
  double scalarMin = 0, scalarMax = 0;
  Bounds bounds() const;
};

struct TetrahedralizeOptions {
  std::string field;          // point (or cell) array to render; empty: the first
  bool mergePoints = false;   // merge coincident points before splitting cells
  bool cellToPoint = false;   // average a cell array onto the points (default: render it per cell, constant)
};

struct TetrahedralizeReport {
  size_t inputCells = 0;
  std::map<int, size_t> cellTypes;   // VTK type -> count in the input
  size_t tets = 0;
  size_t zeroVolume = 0;             // skipped
  size_t inverted = 0;               // re-oriented
  size_t lowerDimensional = 0;       // 0D/1D/2D cells, skipped
  size_t mergedPoints = 0;
  std::string field;
  bool fieldFromCells = false;       // the field is a cell array
  bool cellToPoint = false;          // ... averaged onto the points (TetrahedralizeOptions::cellToPoint)
  bool fieldIsMagnitude = false;     // a vector array rendered as its magnitude
};

// Reads .vtk (legacy ASCII/binary), .vtu (XML: ascii, base64, appended raw,
// zlib) or .off by extension. Throws InputError naming the file on bad input.
UnstructuredGrid readMesh(const std::string& path);
UnstructuredGrid readVtkLegacy(const std::string& path);
UnstructuredGrid readVtu(const std::string& path);
UnstructuredGrid readOff(const std::string& path);
// Pieces [first, first + count) of a .vtu (count < 0: all); `pieces` gets the file's piece count.
UnstructuredGrid readVtuPieces(const std::string& path, int first, int count, int* pieces = nullptr);

// A parallel VTU (.pvtu): its piece files (paths relative to the .pvtu made
// absolute) and the point and cell arrays it declares.
struct PvtuIndex {
  std::vector<std::string> pieces;  // each file once (a piece listed twice is an error)
  std::vector<std::string> pointArrays, cellArrays;
  std::vector<int> pointComponents, cellComponents;  // NumberOfComponents of each (default 1)
  std::string globalIds;  // the point array PPointData names as GlobalIds, if any
};
PvtuIndex readPvtuIndex(const std::string& path);
// All pieces of a .pvtu as one grid (one process), with the checks the
// collective reader (readMeshShare) applies (docs/formats.md); points with
// the same global id (the pieces' shared points, which must coincide) become
// one, in global id order.
UnstructuredGrid readPvtu(const std::string& path);
// A .pvd collection's files in time-step order (paths made absolute): a
// non-numeric, NaN or infinite timestep is an error, unsorted ones are
// sorted (as ParaView does), two data sets at one time step are an error.
std::vector<std::string> readPvdFiles(const std::string& path);

// Writes any grid as VTK XML (.vtu, appended raw, zlib), every array in
// double precision; `globalIds` (optional, one per point) as the point array
// "GlobalNodeIds", flagged GlobalIds.
void writeGridVtu(const std::string& path, const UnstructuredGrid& grid, const std::vector<int64_t>* globalIds = nullptr);

// Splits a grid into `pieces` .vtu files and a .pvtu that lists them
// (`tetvr split`): slabs of equal cell counts along the longest axis (by cell
// centroid), or round robin (cell i to piece i mod N). Each piece holds its
// cells, the points they use, every array, and the points' global ids.
enum class SplitMode { Slabs, RoundRobin };
void writePvtu(const std::string& pvtuPath, const UnstructuredGrid& grid, int pieces, SplitMode mode);
// The piece files writePvtu writes beside `pvtuPath` (NAME_<i>.vtu).
std::vector<std::string> pvtuPieceFiles(const std::string& pvtuPath, int pieces);

// Splits every 3D cell into tetrahedra conformingly, picks the scalar, merges
// points if asked, skips zero-volume tets and re-orients inverted ones.
TetMesh tetrahedralize(const UnstructuredGrid& grid, const TetrahedralizeOptions& options,
                       TetrahedralizeReport* report = nullptr);

// Convenience: readMesh + tetrahedralize.
TetMesh loadTetMesh(const std::string& path, const TetrahedralizeOptions& options,
                    TetrahedralizeReport* report = nullptr);

// A TetMesh as a renderer's part: views of its nodes, cells and point or cell
// scalars, its nodes ordered by index (NodeOrder::PointIndex). Valid while
// the mesh lives; an empty mesh gives an empty part.
MeshPart viewAsPart(const TetMesh& mesh);
// Appends `piece` (its node indices shifted past `into`'s nodes).
void appendMesh(TetMesh& into, const TetMesh& piece);

// Writes a TetMesh as VTK XML (.vtu, appended raw, optionally zlib-compressed).
void writeVtu(const std::string& path, const TetMesh& mesh, bool compress = true);

}  // namespace tetvr
