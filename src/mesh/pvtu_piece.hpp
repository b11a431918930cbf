// The checks every reader of pieces applies, whether one process reads them
// all (readPvtu: `tetvr info`, tetvr.read, the viewer) or each rank reads its
// own (readMeshShare: `tetvr render`): one rule each, docs/formats.md.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "tetvr/mesh.hpp"

namespace tetvr::mesh {

// One piece as read: the GlobalIds array (if any) taken out of the point
// arrays into `ids`, each a whole number in [0, 2^53) (NaN refused).
struct Piece {
  UnstructuredGrid grid;
  std::vector<uint64_t> ids;
  bool hasIds = false;
  bool empty() const { return grid.pointCount() == 0 && grid.cellCount() == 0; }
};

// Piece k of a .pvtu, checked against the index: every array the index
// declares is there with the declared number of components. An empty piece
// (no points, no cells) carries nothing and is not checked.
Piece readPvtuPiece(const PvtuIndex& idx, size_t k, const std::string& pvtu);
// A grid read some other way (a multi-piece .vtu): its ids taken out.
Piece pieceOf(UnstructuredGrid grid, const std::string& idName);

// "p:name:components;...c:name:components;" sorted by name: two pieces with
// the same arrays have the same signature (in any order).
std::string arraySignature(const UnstructuredGrid& g);
// Throws InputError naming both pieces and the first array that differs
// (missing from one, or a different number of components).
void checkSameArrays(const std::string& sigA, const std::string& sourceA, const std::string& sigB,
                     const std::string& sourceB);

// A point's global id, its coordinates (a 64-bit digest of their exact
// values: equal digests for coinciding points; a false match of two others
// has odds of 2^-64) and where it is: the records of several pieces, on
// several ranks, are checked together (equal ids must name coinciding points).
struct IdRecord {
  uint64_t id;
  uint64_t where;  // the coordinates' digest
  uint32_t piece;  // an index the caller can name
  uint32_t point;  // the point's index in its piece
};
static_assert(sizeof(IdRecord) == 24, "IdRecord goes on the wire");
IdRecord idRecord(const Piece& p, size_t i, uint32_t piece);
// Sorts `records` and throws InputError if one id names two points whose
// coordinates differ, naming both pieces (by `pieceName`), points and the id.
void checkGlobalIds(std::vector<IdRecord>& records, const std::function<std::string(uint64_t)>& pieceName);

// The field to render when none is asked for: the first point array the
// index declares (not the ids), else its first cell array, else the first
// point (else cell) array of `g`; empty if there is none.
std::string defaultField(const PvtuIndex* idx, const UnstructuredGrid* g);

}  // namespace tetvr::mesh
