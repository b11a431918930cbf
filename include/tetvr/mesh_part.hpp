// One rank's part of a distributed mesh, as views of the caller's arrays.
//
// Each rank hands the renderer its own cells: points, cells (four point
// indices per tetrahedron, or mixed cells with their types, local to the rank), one scalar per point or per cell, and
// optionally a global id per point. Nothing is copied until the renderer
// builds its compact 16-byte nodes and cells; any numeric type and any
// stride (a column of a structured array) is read in place.
//
// Cells that share a face across two ranks still meet bit for bit: the
// renderer orders every cell's vertices canonically, by global node id when
// ids are given, otherwise by exact coordinates (so a partitioned simulation
// mesh with duplicated interface points works without ids).
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>

namespace tetvr {

enum class ScalarType : uint8_t { Float32, Float64, Int32, Int64, UInt32, UInt64, UInt8 };

// A strided view of `count` tuples of `components` numbers of type `type`.
struct ArrayView {
  const void* data = nullptr;
  size_t count = 0;        // tuples
  int components = 1;
  ScalarType type = ScalarType::Float64;
  ptrdiff_t stride = 0;    // bytes from one tuple to the next; 0: packed

  bool empty() const { return count == 0; }
  size_t elementSize() const;
  ptrdiff_t tupleStride() const { return stride ? stride : ptrdiff_t(elementSize()) * components; }
  // Component `c` of tuple `i`, converted to double (set-up code, not hot loops).
  double at(size_t i, int c = 0) const;
  // The same as an integer (indices, ids): exact for every integer type.
  int64_t index(size_t i, int c = 0) const;

  template <class T>
  static ArrayView of(std::span<const T> values, int components = 1);
  template <class T>
  static ArrayView of(const T* values, size_t tuples, int components = 1, ptrdiff_t stride = 0) {
    ArrayView v = of(std::span<const T>(values, 0), components);
    v.data = values, v.count = tuples, v.stride = stride;
    return v;
  }
};

// How vertices are ordered canonically across ranks.
enum class NodeOrder : uint8_t {
  Auto,         // global ids if given, else coordinates
  GlobalIds,    // `globalNodeIds` (required)
  Coordinates,  // exact (x, y, z) of the stored float positions
  PointIndex,   // the local point index: for one rank holding the whole mesh,
                // or parts already numbered consistently (each point's index
                // increases with its global id)
};

struct MeshPart {
  ArrayView points;         // 3 components per point
  ArrayView tets;           // 4 point indices per tetrahedron (any orientation), or
  // mixed cells: `cells` holds 8 point indices per cell in VTK hexahedron
  // order (a voxel in hexahedron order, a wedge as 0 1 2 2 3 4 5 5, a pyramid
  // as 0 1 2 3 4 4 4 4, a tetrahedron in the first 4; tetvr::nativeSlots) and
  // `cellTypes` each cell's VTK type (10 tetrahedron, 11 voxel, 12
  // hexahedron, 13 wedge, 14 pyramid). Give `tets` or these two.
  ArrayView cells;
  ArrayView cellTypes;
  ArrayView pointScalars;   // 1 per point, or
  ArrayView cellScalars;    // 1 per cell: rendered piecewise constant
  ArrayView globalNodeIds;  // optional: 1 integer per point
  NodeOrder order = NodeOrder::Auto;
  std::string field;        // the scalar's name (stats, legends)
  std::string source;       // names this part in error messages (a file, "rank 3")
};

// Where the renderer draws each rank's cells.
enum class Distribution : uint8_t {
  AsGiven,     // every rank draws the cells it was given
  RoundRobin,  // the paper's: global cell g (in rank order) goes to rank g mod P
};

// --- inline definitions ---------------------------------------------------------

template <class T>
ArrayView ArrayView::of(std::span<const T> values, int components) {
  ArrayView v;
  v.data = values.data();
  v.components = components;
  v.count = components > 0 ? values.size() / size_t(components) : 0;
  if constexpr (std::is_same_v<T, float>) v.type = ScalarType::Float32;
  else if constexpr (std::is_same_v<T, double>) v.type = ScalarType::Float64;
  else if constexpr (std::is_same_v<T, int32_t>) v.type = ScalarType::Int32;
  else if constexpr (std::is_same_v<T, int64_t> || (std::is_same_v<T, long long> && sizeof(long long) == 8))
    v.type = ScalarType::Int64;
  else if constexpr (std::is_same_v<T, uint32_t>) v.type = ScalarType::UInt32;
  else if constexpr (std::is_same_v<T, uint8_t>) v.type = ScalarType::UInt8;
  else if constexpr (std::is_same_v<T, uint64_t> || (std::is_same_v<T, unsigned long long> && sizeof(T) == 8))
    v.type = ScalarType::UInt64;
  else
    static_assert(sizeof(T) == 0, "ArrayView: float, double, uint8 or a 32/64-bit integer type");
  return v;
}

}  // namespace tetvr
