// Cells that cross the near plane (the camera is inside or next to the mesh).
// The part in front of the plane is a convex polyhedron: the original faces,
// clipped, and a cap on the near plane. New vertices are computed from each
// edge in canonical (id) order, so neighbours sharing a face or an edge get
// the same points; faces that are not clipped use exactly the formulas of the
// fast path, so they stay bitwise equal with unclipped neighbours. Exact
// 128-bit edge functions, the same tie rule.
#include <algorithm>

#include "render/scan_converter.hpp"

namespace tetvr::render {
namespace {

using I128 = Int128;

struct Vtx {
  uint64_t key;  // node: id * 2^32 + id; clip point on edge (a < b): a * 2^32 + b
  I128 X, Y;
};

struct Edge {
  int p, q;      // vertex indices, key(p) < key(q)
  I128 dx, dy;
  int tie;
  int want;      // required bit
};

enum class Interp { Bary, Plane, Cap };

struct Face {
  std::vector<int> edges;  // indices into the edge list
  Interp kind;
  bool front;
  // Bary: the face's plane in screen space, exactly as the unclipped path builds it.
  FacePlane bary;
  // Plane: n . X = c in eye space, scalar s = s0 + g . (X - x0).
  Vec3 n, x0, g;
  double c, s0;
};

I128 edgeAt(const Edge& e, const std::vector<Vtx>& v, I128 Px, I128 Py) {
  return e.dx * (Py - v[size_t(e.p)].Y) - e.dy * (Px - v[size_t(e.p)].X);
}

}  // namespace

void scanConvertClipped(const FrameContext& f, const uint32_t id[4], int sigma, const float* constant,
                        std::vector<RaySegment>& out) {
  const view::ViewTransform& vt = *f.view;
  const double nearD = vt.nearDepth();
  Vec3 e[4];
  double s[4];
  bool in[4];
  for (int i = 0; i < 4; ++i) {
    const Node& nd = f.nodes[id[i]];
    view::EyePoint ep = vt.toEye(nd.x, nd.y, nd.z);
    e[i] = Vec3(ep.x, ep.y, ep.d);
    s[i] = constant ? *constant : nd.s;
    in[i] = !f.behind[id[i]];
  }
  // The projected nodes, with a constant scalar for cell data (see rasterizeTet).
  view::ProjectedNode pn[4];
  for (int i = 0; i < 4; ++i) {
    pn[i] = f.proj[id[i]];
    if (constant) pn[i].hs = vt.parallel() ? double(*constant) : double(*constant) * pn[i].h;
  }
  std::vector<Vtx> V;
  int nodeV[4] = {-1, -1, -1, -1};
  for (int i = 0; i < 4; ++i)
    if (in[i]) {
      nodeV[i] = int(V.size());
      V.push_back({uint64_t(id[i]) * (uint64_t(1) << 32) + id[i], f.proj[id[i]].X, f.proj[id[i]].Y});
    }
  int clipV[4][4];
  for (auto& r : clipV) std::fill(r, r + 4, -1);
  for (int ed = 0; ed < 6; ++ed) {
    int a = kEdgeA[ed], b = kEdgeB[ed];  // id[a] < id[b]: canonical
    if (in[a] == in[b]) continue;
    double t = (nearD - e[a].z) / (e[b].z - e[a].z);
    view::EyePoint p{e[a].x + t * (e[b].x - e[a].x), e[a].y + t * (e[b].y - e[a].y), nearD};
    double u, v;
    vt.toScreen(p, u, v);
    clipV[a][b] = clipV[b][a] = int(V.size());
    V.push_back({uint64_t(id[a]) * (uint64_t(1) << 32) + id[b], view::ViewTransform::toFixed(u),
                 view::ViewTransform::toFixed(v)});
  }
  std::vector<Edge> E;
  auto edgeOf = [&](int p, int q) {
    if (V[size_t(p)].key > V[size_t(q)].key) std::swap(p, q);
    for (size_t i = 0; i < E.size(); ++i)
      if (E[i].p == p && E[i].q == q) return int(i);
    Edge ed;
    ed.p = p, ed.q = q;
    ed.dx = V[size_t(q)].X - V[size_t(p)].X;
    ed.dy = V[size_t(q)].Y - V[size_t(p)].Y;
    ed.tie = (ed.dy < 0 || (ed.dy == 0 && ed.dx > 0)) ? 1 : 0;
    ed.want = 0;
    E.push_back(ed);
    return int(E.size() - 1);
  };
  std::vector<Face> faces;
  std::vector<std::vector<int>> faceWant;  // per face, per edge: required bit
  std::vector<std::pair<int, int>> capEdges;
  auto sideOf = [&](int ei, const std::vector<int>& poly) {
    I128 sum = 0;
    for (int w : poly) sum += edgeAt(E[size_t(ei)], V, V[size_t(w)].X, V[size_t(w)].Y);
    return sum > 0 ? 1 : (sum < 0 ? -1 : 0);
  };
  for (int fc = 0; fc < 4; ++fc) {
    const int* fv = kFaceV[fc];
    int nin = in[fv[0]] + in[fv[1]] + in[fv[2]];
    if (nin == 0) continue;
    std::vector<int> poly;
    int cyc[3] = {fv[0], fv[1], fv[2]};
    for (int t = 0; t < 3; ++t) {
      int a = cyc[t], b = cyc[(t + 1) % 3];
      if (in[a]) poly.push_back(nodeV[a]);
      if (in[a] != in[b]) poly.push_back(clipV[a][b]);
    }
    if (poly.size() < 3) continue;
    I128 area = 0;  // shoelace, in the face's canonical cycle
    for (size_t t = 0; t < poly.size(); ++t) {
      const Vtx& p = V[size_t(poly[t])];
      const Vtx& q = V[size_t(poly[(t + 1) % poly.size()])];
      area += p.X * q.Y - q.X * p.Y;
    }
    if (area == 0) continue;
    Face face{};
    face.front = kFaceSign[fc] * sigma * (area > 0 ? 1 : -1) > 0;
    std::vector<int> wants;
    bool degenerate = false;
    for (size_t t = 0; t < poly.size(); ++t) {
      int ei = edgeOf(poly[t], poly[(t + 1) % poly.size()]);
      int side = sideOf(ei, poly);
      if (side == 0) degenerate = true;
      face.edges.push_back(ei);
      wants.push_back(side > 0 ? 1 : 0);
      bool clipP = V[size_t(poly[t])].key % (uint64_t(1) << 32) != V[size_t(poly[t])].key >> 32;
      bool clipQ = V[size_t(poly[(t + 1) % poly.size()])].key % (uint64_t(1) << 32) !=
                   V[size_t(poly[(t + 1) % poly.size()])].key >> 32;
      if (clipP && clipQ) capEdges.push_back({poly[t], poly[(t + 1) % poly.size()]});
    }
    if (degenerate) continue;
    if (nin == 3) {
      face.kind = Interp::Bary;
      face.bary = makeFacePlane<I128>(pn[fv[0]], pn[fv[1]], pn[fv[2]]);
    } else {
      face.kind = Interp::Plane;
      Vec3 a = e[fv[0]], b = e[fv[1]], c = e[fv[2]];
      face.n = cross(b - a, c - a);
      face.c = dot(face.n, a);
      face.x0 = a;
      face.s0 = s[fv[0]];
      double nn = dot(face.n, face.n);
      face.g = (1.0 / nn) * ((s[fv[1]] - s[fv[0]]) * cross(c - a, face.n) + (s[fv[2]] - s[fv[0]]) * cross(face.n, b - a));
    }
    faces.push_back(face);
    faceWant.push_back(wants);
  }
  // The cap on the near plane, bounded by the clipped faces' near edges.
  std::vector<int> capPoly;
  for (auto [p, q] : capEdges) {
    if (std::find(capPoly.begin(), capPoly.end(), p) == capPoly.end()) capPoly.push_back(p);
    if (std::find(capPoly.begin(), capPoly.end(), q) == capPoly.end()) capPoly.push_back(q);
  }
  if (capPoly.size() >= 3) {
    Face cap{};
    cap.kind = Interp::Cap;
    cap.front = true;
    std::vector<int> wants;
    bool degenerate = false;
    for (auto [p, q] : capEdges) {
      int ei = edgeOf(p, q);
      if (std::find(cap.edges.begin(), cap.edges.end(), ei) != cap.edges.end()) continue;
      int side = sideOf(ei, capPoly);
      if (side == 0) degenerate = true;
      cap.edges.push_back(ei);
      wants.push_back(side > 0 ? 1 : 0);
    }
    // Scalar gradient of the whole cell, for values on the cap.
    Vec3 r1 = e[1] - e[0], r2 = e[2] - e[0], r3 = e[3] - e[0];
    double det = dot(r1, cross(r2, r3));
    Vec3 ds(s[1] - s[0], s[2] - s[0], s[3] - s[0]);
    Vec3 c23 = cross(r2, r3), c31 = cross(r3, r1), c12 = cross(r1, r2);
    cap.g = (1.0 / det) * (ds.x * c23 + ds.y * c31 + ds.z * c12);
    cap.x0 = e[0];
    cap.s0 = s[0];
    if (!degenerate && std::isfinite(det) && det != 0) {
      faces.push_back(cap);
      faceWant.push_back(wants);
    }
  }
  if (faces.empty()) return;
  // Pixel range: the box of all polyhedron vertices.
  I128 minX = V[0].X, maxX = V[0].X, minY = V[0].Y, maxY = V[0].Y;
  for (auto& v : V) minX = std::min(minX, v.X), maxX = std::max(maxX, v.X), minY = std::min(minY, v.Y), maxY = std::max(maxY, v.Y);
  const int64_t one = int64_t(1) << view::kFixedShift;
  int64_t x0 = std::max<int64_t>(0, ceilDiv(int64_t(std::max<I128>(minX, -(I128(1) << 62))), one));
  int64_t x1 = std::min<int64_t>(vt.width() - 1, floorDiv(int64_t(std::min<I128>(maxX, I128(1) << 62)), one));
  int64_t y0 = std::max<int64_t>(0, ceilDiv(int64_t(std::max<I128>(minY, -(I128(1) << 62))), one));
  int64_t y1 = std::min<int64_t>(vt.height() - 1, floorDiv(int64_t(std::min<I128>(maxY, I128(1) << 62)), one));
  std::vector<I128> Ev(E.size());
  std::vector<int> bit(E.size());
  ScanCounters dummy;
  auto faceValues = [&](const Face& F, int x, int y, double& hv, double& hsv) {
    if (F.kind == Interp::Bary) {
      hv = F.bary.h(x, y);
      hsv = F.bary.hs(x, y);
      return;
    }
    double a = vt.rayA(x), b = vt.rayB(y), d;
    Vec3 X;
    if (F.kind == Interp::Cap) {
      d = nearD;
      X = vt.parallel() ? Vec3(a, b, d) : Vec3(a * d, b * d, d);
    } else if (vt.parallel()) {
      d = (F.c - F.n.x * a - F.n.y * b) / F.n.z;
      X = Vec3(a, b, d);
    } else {
      d = F.c / (F.n.x * a + F.n.y * b + F.n.z);
      X = Vec3(a * d, b * d, d);
    }
    double sv = F.s0 + dot(F.g, X - F.x0);
    if (vt.parallel()) hv = d, hsv = sv;
    else hv = 1.0 / d, hsv = sv / d;
  };
  auto sink = [&](uint32_t x, uint32_t y, float zin, float zout, const float* rgba) {
    out.push_back({packPixel(x, y), zin, zout, rgba[0], rgba[1], rgba[2], rgba[3]});
  };
  for (int64_t y = y0; y <= y1; ++y)
    for (int64_t x = x0; x <= x1; ++x) {
      I128 Px = I128(x) * one, Py = I128(y) * one;
      for (size_t i = 0; i < E.size(); ++i) {
        Ev[i] = edgeAt(E[i], V, Px, Py);
        bit[i] = Ev[i] + E[i].tie > 0 ? 1 : 0;
      }
      int fi = -1, bi = -1;
      for (size_t q = 0; q < faces.size(); ++q) {
        bool inside = true;
        for (size_t t = 0; t < faces[q].edges.size() && inside; ++t)
          inside = bit[size_t(faces[q].edges[t])] == faceWant[q][t];
        if (!inside) continue;
        if (faces[q].front && fi < 0) fi = int(q);
        if (!faces[q].front && bi < 0) bi = int(q);
      }
      if (fi < 0 || bi < 0) continue;
      double hF, hsF, hB, hsB;
      faceValues(faces[size_t(fi)], int(x), int(y), hF, hsF);
      faceValues(faces[size_t(bi)], int(x), int(y), hB, hsB);
      emitPixelValues(f, int(x), int(y), hF, hsF, hB, hsB, -1, sink, dummy);
    }
}

}  // namespace tetvr::render
