// The library's tetrahedral mesh of one field, as the Python package holds
// it (tetvr.Mesh.tetrahedra): what a Renderer, a boundary or an isosurface
// is made from.
#pragma once
#include "tetvr/mesh.hpp"

namespace tetvr::py {

struct PyTetMesh {
  TetMesh mesh;
  TetrahedralizeReport report;
  Bounds usedBounds() const {  // the nodes the cells use: what the renderer's bounds are
    Bounds b;
    for (size_t c = 0; c < mesh.cells.size(); ++c) {
      uint32_t v[8];
      const int n = mesh.cellNodes(c, v);
      for (int k = 0; k < n; ++k) b.extend(Vec3(mesh.nodes[v[k]].x, mesh.nodes[v[k]].y, mesh.nodes[v[k]].z));
    }
    return b;
  }
};

}  // namespace tetvr::py
