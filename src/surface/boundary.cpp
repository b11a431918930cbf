// The boundary of a mesh: the faces that exactly one cell uses, matched by
// their corners' exact coordinates (face_key.hpp), on one rank or over all.
//
// Under P ranks a face that a rank's own cells use once may be the other
// side of another rank's face. Each rank sends each such candidate's key to
// the owner rank hash(key) mod P; the owner counts every key's uses over the
// ranks and answers, per key in the order received, whether it was used
// once. Two all-to-all exchanges; no rank ever holds more than its share of
// the candidates.
#include <algorithm>
#include <cstring>
#include <numeric>

#include "mesh/split_cells.hpp"
#include "surface/face_key.hpp"
#include "tetvr/surface_mesh.hpp"

namespace tetvr {
namespace {

using surface::FaceKey;

// A tetrahedron's faces, wound outwards for a positively oriented one.
constexpr int kTetFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

// One face of one cell: its distinct nodes in cyclic order.
struct CellFace {
  uint32_t node[4];
  int n = 0;
};

// The faces of cell c with their distinct corners (by coordinates: a face
// collapsed to an edge or a point by repeated nodes or coincident points
// has none and is left out).
template <class F>
void forEachFace(const TetMesh& m, size_t c, F&& f) {
  uint32_t v[8];
  const int nv = m.cellNodes(c, v);
  auto same = [&](uint32_t a, uint32_t b) {
    return a == b || surface::floatBits(m.nodes[a].x, m.nodes[a].y, m.nodes[a].z) ==
                          surface::floatBits(m.nodes[b].x, m.nodes[b].y, m.nodes[b].z);
  };
  auto emit = [&](const uint32_t* q, int k, int index) {
    CellFace face;
    for (int i = 0; i < k; ++i)
      if (!same(q[i], q[(i + k - 1) % k])) face.node[face.n++] = q[i];
    if (face.n == 4 && (same(face.node[0], face.node[2]) || same(face.node[1], face.node[3]))) return;
    if (face.n >= 3) f(face, index);
  };
  if (nv == 4) {
    for (int i = 0; i < 4; ++i) {
      const uint32_t q[3] = {v[kTetFaces[i][0]], v[kTetFaces[i][1]], v[kTetFaces[i][2]]};
      emit(q, 3, i);
    }
  } else {
    for (int i = 0; i < 6; ++i) {
      const auto& h = mesh::kHexFaces[i];
      const uint32_t q[4] = {v[h[0]], v[h[1]], v[h[2]], v[h[3]]};
      emit(q, 4, i);
    }
  }
}

FaceKey keyOf(const TetMesh& m, const CellFace& f) {
  std::array<uint32_t, 3> c[4];
  for (int i = 0; i < f.n; ++i) c[i] = surface::floatBits(m.nodes[f.node[i]].x, m.nodes[f.node[i]].y, m.nodes[f.node[i]].z);
  return surface::makeFaceKey(c, f.n);
}

struct Candidate {
  uint64_t hash;
  uint32_t cell;
  uint8_t face;
};

}  // namespace

SurfaceMesh boundarySurface(const TetMesh& m, const BoundarySelection& select, Transport* transport) {
  if (select.values && select.values->size() != m.nodes.size())
    throw InputError("boundary selection: " + std::to_string(select.values->size()) + " values for " +
                     std::to_string(m.nodes.size()) + " nodes");
  if (select.cellValues && select.cellValues->size() != m.cells.size())
    throw InputError("boundary selection: " + std::to_string(select.cellValues->size()) + " values for " +
                     std::to_string(m.cells.size()) + " cells");
  // 1. Every face of every local cell (of the chosen ones), by hash.
  std::vector<Candidate> all;
  all.reserve(m.cells.size() * 4);
  for (size_t c = 0; c < m.cells.size(); ++c)
    if (!select.cellValues || ((*select.cellValues)[c] >= select.lo && (*select.cellValues)[c] <= select.hi))
      forEachFace(m, c, [&](const CellFace& f, int index) { all.push_back({keyOf(m, f).hash(), uint32_t(c), uint8_t(index)}); });
  std::sort(all.begin(), all.end(), [](const Candidate& a, const Candidate& b) {
    return a.hash != b.hash ? a.hash < b.hash : a.cell != b.cell ? a.cell < b.cell : a.face < b.face;
  });
  auto faceOf = [&](const Candidate& cd) {
    CellFace out;
    forEachFace(m, cd.cell, [&](const CellFace& f, int index) {
      if (index == cd.face) out = f;
    });
    return out;
  };
  // Runs of equal hashes; within one, equal full keys (different faces with
  // equal hashes are rare: a run is almost always one face, seen once or twice).
  std::vector<Candidate> once;  // used by one local cell
  std::vector<FaceKey> onceKeys;
  std::vector<std::pair<FaceKey, size_t>> group;
  for (size_t i = 0; i < all.size();) {
    size_t j = i + 1;
    while (j < all.size() && all[j].hash == all[i].hash) ++j;
    group.clear();
    for (size_t k = i; k < j; ++k) group.emplace_back(keyOf(m, faceOf(all[k])), k);
    std::sort(group.begin(), group.end());
    for (size_t a = 0; a < group.size();) {
      size_t b = a + 1;
      while (b < group.size() && group[b].first == group[a].first) ++b;
      if (b == a + 1) {
        once.push_back(all[group[a].second]);
        onceKeys.push_back(group[a].first);
      }
      a = b;
    }
    i = j;
  }
  // 2. Over the ranks: a local candidate is boundary when no other rank uses it.
  std::vector<uint8_t> isBoundary(once.size(), 1);
  if (transport && transport->size() > 1) {
    const int P = transport->size();
    std::vector<std::vector<std::byte>> out(static_cast<size_t>(P));
    std::vector<std::vector<size_t>> sentIndex(static_cast<size_t>(P));
    for (size_t i = 0; i < once.size(); ++i) {
      const int owner = int(once[i].hash % uint64_t(P));
      auto& buf = out[size_t(owner)];
      const size_t at = buf.size();
      buf.resize(at + sizeof(FaceKey));
      std::memcpy(buf.data() + at, &onceKeys[i], sizeof(FaceKey));
      sentIndex[size_t(owner)].push_back(i);
    }
    std::vector<size_t> sizes;
    std::vector<std::byte> in = transport->allToAll(out, &sizes);
    const size_t n = in.size() / sizeof(FaceKey);
    std::vector<FaceKey> got(n);
    if (n) std::memcpy(got.data(), in.data(), n * sizeof(FaceKey));
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), size_t(0));
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return got[a] < got[b]; });
    std::vector<uint8_t> single(n, 0);
    for (size_t a = 0; a < n;) {
      size_t b = a + 1;
      while (b < n && got[order[b]] == got[order[a]]) ++b;
      if (b == a + 1) single[order[a]] = 1;
      a = b;
    }
    // Answers go back in the order each source sent its keys.
    std::vector<std::vector<std::byte>> answers(static_cast<size_t>(P));
    size_t at = 0;
    for (int r = 0; r < P; ++r) {
      const size_t k = sizes[size_t(r)] / sizeof(FaceKey);
      answers[size_t(r)].resize(k);
      for (size_t i = 0; i < k; ++i) answers[size_t(r)][i] = std::byte(single[at + i]);
      at += k;
    }
    std::vector<size_t> answerSizes;
    std::vector<std::byte> back = transport->allToAll(answers, &answerSizes);
    size_t pos = 0;
    for (int r = 0; r < P; ++r) {
      if (answerSizes[size_t(r)] != sentIndex[size_t(r)].size())
        throw std::runtime_error("boundary: rank " + std::to_string(r) + " answered " +
                                 std::to_string(answerSizes[size_t(r)]) + " of " +
                                 std::to_string(sentIndex[size_t(r)].size()) + " faces");
      for (size_t i : sentIndex[size_t(r)]) isBoundary[i] = uint8_t(back[pos++]);
    }
  }
  // 3. The kept faces as triangles, in (cell, face) order, points shared.
  std::vector<size_t> kept;
  for (size_t i = 0; i < once.size(); ++i)
    if (isBoundary[i]) kept.push_back(i);
  std::sort(kept.begin(), kept.end(), [&](size_t a, size_t b) {
    return once[a].cell != once[b].cell ? once[a].cell < once[b].cell : once[a].face < once[b].face;
  });
  SurfaceMesh s;
  s.source = "boundary";
  std::vector<uint32_t> pointOf(m.nodes.size(), UINT32_MAX);
  auto point = [&](uint32_t node) {
    if (pointOf[node] == UINT32_MAX) {
      pointOf[node] = uint32_t(s.pointCount());
      const Node& n = m.nodes[node];
      s.points.insert(s.points.end(), {n.x, n.y, n.z});
      s.scalars.push_back(n.s);
    }
    return pointOf[node];
  };
  auto inRange = [&](uint32_t node) {
    const double v = (*select.values)[node];
    return v >= select.lo && v <= select.hi;
  };
  for (size_t i : kept) {
    const CellFace f = faceOf(once[i]);
    if (select.values) {
      bool every = true;
      for (int k = 0; k < f.n; ++k) every = every && inRange(f.node[k]);
      if (!every) continue;
    }
    // Wound outwards: against the cell's centroid (any orientation of input cells).
    uint32_t v[8];
    const int nv = m.cellNodes(once[i].cell, v);
    Vec3 centre, fc;
    for (int k = 0; k < nv; ++k) centre = centre + (1.0 / nv) * Vec3(m.nodes[v[k]].x, m.nodes[v[k]].y, m.nodes[v[k]].z);
    auto P = [&](uint32_t node) { return Vec3(m.nodes[node].x, m.nodes[node].y, m.nodes[node].z); };
    for (int k = 0; k < f.n; ++k) fc = fc + (1.0 / f.n) * P(f.node[k]);
    Vec3 normal;
    for (int k = 0; k < f.n; ++k) normal = normal + cross(P(f.node[k]) - fc, P(f.node[(k + 1) % f.n]) - fc);
    const bool flip = dot(normal, fc - centre) < 0;
    auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
      if (flip) std::swap(b, c);
      s.triangles.insert(s.triangles.end(), {point(a), point(b), point(c)});
    };
    if (f.n == 3) tri(f.node[0], f.node[1], f.node[2]);
    else mesh::splitQuad(f.node[0], f.node[1], f.node[2], f.node[3], tri);
  }
  return s;
}

}  // namespace tetvr
