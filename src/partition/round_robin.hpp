// Round-robin cell distribution: which cells and nodes rank r of P receives.
#pragma once
#include "tetvr/mesh.hpp"

namespace tetvr::partition {

// Cells i with i mod P == rank, and the nodes they use, renumbered in
// increasing global id order (so sorting by local id sorts by global id).
TetMesh extractRoundRobin(const TetMesh& global, int rank, int P);

}  // namespace tetvr::partition
