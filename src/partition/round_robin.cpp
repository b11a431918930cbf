#include "partition/round_robin.hpp"

#include <algorithm>

namespace tetvr::partition {

TetMesh extractRoundRobin(const TetMesh& g, int rank, int P) {
  TetMesh m;
  m.field = g.field;
  std::vector<uint32_t> ids;
  for (size_t c = size_t(rank); c < g.cells.size(); c += size_t(P))
    for (uint32_t v : g.cells[c].v) ids.push_back(v);
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  m.nodes.resize(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) m.nodes[i] = g.nodes[ids[i]];
  for (size_t c = size_t(rank); c < g.cells.size(); c += size_t(P)) {
    Cell cell;
    for (int k = 0; k < 4; ++k)
      cell.v[k] = uint32_t(std::lower_bound(ids.begin(), ids.end(), g.cells[c].v[k]) - ids.begin());
    m.cells.push_back(cell);
  }
  m.scalarMin = g.scalarMin;
  m.scalarMax = g.scalarMax;
  return m;
}

}  // namespace tetvr::partition
