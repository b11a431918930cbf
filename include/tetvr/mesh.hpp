// The mesh model. Readers produce an UnstructuredGrid (any VTK cell types, any
// named arrays); tetrahedralize() turns it into the TetMesh the renderer uses:
// 16-byte nodes carrying the chosen scalar, 16-byte positively oriented tets
// and, unless split, the native cells (hexahedra, voxels, wedges, pyramids)
// with their own interpolation (docs/rendering_model.md).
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

// The last four of a native cell's eight node indices (TetMesh::cellTail).
struct CellTail {
  uint32_t v[4];
};

// A native cell's eight node indices in VTK hexahedron order: a voxel in
// hexahedron order, a wedge as (0 1 2 2 3 4 5 5), a pyramid as (0 1 2 3 4 4 4
// 4) (the hexahedron with those nodes repeated has the same geometry and,
// in VTK's shape functions, the same field). `vtkType` 11, 12, 13 or 14.
// Throws InputError (naming `where`) for any other type.
void nativeSlots(int vtkType, const int64_t* ids, int64_t count, int64_t out[8], const std::string& where);
// The VTK cell types rendered natively (their own interpolation).
inline bool isNativeType(int vtkType) { return vtkType >= 11 && vtkType <= 14; }

// The renderer's mesh: nodes with one scalar, positively oriented tetrahedra
// and native cells.
struct TetMesh {
  std::vector<Node> nodes;
  std::vector<Cell> cells;  // tetrahedra; for a native cell its first four node indices
  // Native cells mixed with the tetrahedra: when any is present, each cell's
  // VTK type (10 for a tetrahedron) and, for native cells, the last four of
  // its eight node indices (see nativeSlots). Both empty for a tetrahedral
  // mesh; otherwise one entry per cell.
  std::vector<uint8_t> cellTypes;
  std::vector<CellTail> cellTail;
  bool mixed() const { return !cellTypes.empty(); }
  mutable std::vector<uint32_t> slotCache;  // viewAsPart's contiguous eight slots per cell (mixed meshes)
  bool isTet(size_t c) const { return cellTypes.empty() || cellTypes[c] == 10; }
  // The cell's node indices: 4 for a tetrahedron, else the 8 slots.
  int cellNodes(size_t c, uint32_t out[8]) const {
    for (int k = 0; k < 4; ++k) out[k] = cells[c].v[k];
    if (isTet(c)) return 4;
    for (int k = 0; k < 4; ++k) out[4 + k] = cellTail[c].v[k];
    return 8;
  }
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
  bool splitCells = false;    // split hexahedra, voxels, wedges and pyramids into tetrahedra (default: native)
};

struct TetrahedralizeReport {
  size_t inputCells = 0;
  std::map<int, size_t> cellTypes;   // VTK type -> count in the input
  size_t tets = 0;                   // tetrahedra made (given, or split from other cells)
  size_t nativeCells = 0;            // hexahedra, voxels, wedges, pyramids kept as they are
  size_t zeroVolume = 0;             // skipped
  size_t inverted = 0;               // re-oriented
  size_t selfIntersecting = 0;       // native cells whose Jacobian changes sign: split into tetrahedra
  size_t lowerDimensional = 0;       // 0D/1D/2D cells, skipped
  size_t mergedPoints = 0;
  std::string field;
  bool fieldFromCells = false;       // the field is a cell array
  bool cellToPoint = false;          // ... averaged onto the points (TetrahedralizeOptions::cellToPoint)
  bool fieldIsMagnitude = false;     // a vector array rendered as its magnitude
};

// Reads .vtk (legacy ASCII/binary), .vtu (XML: ascii, base64, appended raw,
// zlib), .off or a PLOT3D grid (readPlot3d, without a solution) by extension. Throws InputError naming the file on bad input.
UnstructuredGrid readMesh(const std::string& path);
UnstructuredGrid readVtkLegacy(const std::string& path);
UnstructuredGrid readVtu(const std::string& path);
UnstructuredGrid readOff(const std::string& path);
// Pieces [first, first + count) of a .vtu (count < 0: all); `pieces` gets the file's piece count.
UnstructuredGrid readVtuPieces(const std::string& path, int first, int count, int* pieces = nullptr);

// PLOT3D (NASA's structured-grid format), read as VTK's
// vtkMultiBlockPLOT3DReader reads it: whole-file binary, auto-detected (byte
// order, Fortran record markers, single or multi-grid, 2D or 3D, single or
// double precision, IBLANK). Each grid becomes VTK_HEXAHEDRON cells in VTK's
// node order (quads for a 2D grid); all grids go into one UnstructuredGrid.
// Point data: "Density", "Momentum", "StagnationEnergy" from the Q file and
// VTK's derived "Pressure", "Temperature", "Velocity", "VelocityMagnitude";
// "IBlank" where the grid has it. Cell data "GridId" (0-based) for a
// multi-grid file. As VTK hides a cell with a blanked node (IBlank 0),
// such cells are dropped unless keepBlankedCells.
struct Plot3dOptions {
  double gamma = 1.4;             // ratio of specific heats (VTK's Gamma)
  double gasConstant = 1.0;       // VTK's R (Temperature = Pressure / (Density R))
  bool keepBlankedCells = false;  // keep the cells VTK would hide
};
struct Plot3dGridInfo {
  int64_t dims[3] = {1, 1, 1};
  size_t cells = 0, blankedCells = 0;             // cells of the grid; of them, with a blanked node
  double fsmach = 0, alpha = 0, re = 0, time = 0;  // the Q file's header for this grid
};
struct Plot3dInfo {
  bool bigEndian = true, recordMarkers = false, multiGrid = false, doublePrecision = false, iblank = false;
  int dimensions = 3;
  bool hasQ = false, qBigEndian = true, qRecordMarkers = false;
  uint64_t qTrailingBytes = 0;  // after the last grid's solution (ignored, as VTK does)
  std::vector<Plot3dGridInfo> grids;
};
// `q` may be empty (the grid alone). Throws InputError naming the file and
// the byte offset on malformed input (checked against the file's size
// before anything is allocated).
UnstructuredGrid readPlot3d(const std::string& xyz, const std::string& q, const Plot3dOptions& options = {},
                            Plot3dInfo* info = nullptr);
// Whether a path names a PLOT3D grid by its extension (.xyz, .x, .g, .bin, .p3d).
bool isPlot3dPath(const std::string& path);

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

// Keeps tetrahedra and native cells (hexahedra, voxels, wedges, pyramids;
// quadratic ones by their corners), or with `splitCells` splits the native
// cells into tetrahedra conformingly; picks the scalar, merges points if
// asked, skips zero-volume cells, re-orients inverted ones and splits
// self-intersecting native cells (docs/rendering_model.md, "Bad cells").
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

// Writes a TetMesh as VTK XML (.vtu, appended raw, optionally zlib-compressed);
// `tags`: further point arrays of one byte per node (the wing's "body").
struct PointTag {
  std::string name;
  std::vector<uint8_t> values;
};
void writeVtu(const std::string& path, const TetMesh& mesh, bool compress = true, const std::vector<PointTag>& tags = {});

}  // namespace tetvr
