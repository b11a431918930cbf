// Scan conversion of native cells (render/native_cell.hpp): per pixel row,
// the exact winding number of every face's projected boundary cuts the row
// into spans on which the faces the ray crosses are fixed; per pixel, each
// crossed face gives its depth (a triangle's screen-space plane, as a
// tetrahedron's; a bilinear patch's canonical root) and the reference
// coordinates there; the crossings sorted by depth pair up into segments.
#include <algorithm>
#include <cmath>

#include "mesh/cell_map.hpp"
#include "render/native_cell.hpp"

namespace tetvr::render {
namespace {

using I128 = Int128;
constexpr int64_t kOne = int64_t(1) << view::kFixedShift;
constexpr int kHexFaces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

struct Edge {
  int a, b;  // vertex indices (into Cell::vid), vid[a] < vid[b]: canonical direction
  I128 dx, dy;
  int tie;
};

struct Face {
  int n = 0;          // distinct nodes: 3 (a plane) or 4 (a bilinear patch)
  int vert[4];        // vertex indices: a triangle in id order, a patch in canonical cyclic order
  int edge[4], sign[4];  // boundary edges and the direction the face runs them (+1: canonical)
  double ref[4][3];   // reference coordinates of vert[] in this cell
  FacePlane plane;    // triangle
  bool mayFold = false;  // patch: some ray in the cell's box may cross it twice
  bool front = false;    // every vertex in front of the near plane (projected)
};

struct Crossing {
  double d;    // depth (the integral's), exact in eye space
  double key;  // the depth the segment store merges by: a triangle's is its screen-space plane's, as a tetrahedron's
  double r[3];
};

// One cell's set-up for the frame.
struct Cell {
  int nv = 0;
  uint32_t vid[8];          // distinct node ids
  int slotVert[8];          // slot -> vertex
  double eye[8][3];         // vertices in eye coordinates (x, y, depth)
  const view::ProjectedNode* proj[8];
  bool behind = false;      // some vertex lies behind the near plane
  bool vertBehind[8] = {};
  Edge edges[12];
  int ne = 0;
  Face faces[6];
  int nf = 0;
  NativeField field;
};

double cross2(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

void setUp(const FrameContext& f, const uint32_t slot[8], int vtkType, const float* constant, Cell& c) {
  const mesh::CellShape shape = mesh::shapeOf(vtkType);
  c.field.shape = int(shape);
  c.field.constant = constant != nullptr;
  double x[8][3], s[8][1];
  for (int k = 0; k < 8; ++k) {
    int v = 0;
    while (v < c.nv && c.vid[v] != slot[k]) ++v;
    if (v == c.nv) {
      c.vid[c.nv++] = slot[k];
      const Node& nd = f.nodes[slot[k]];
      const view::EyePoint e = f.view->toEye(nd.x, nd.y, nd.z);
      c.eye[v][0] = e.x, c.eye[v][1] = e.y, c.eye[v][2] = e.d;
      c.proj[v] = &f.proj[slot[k]];
      c.vertBehind[v] = f.behind[slot[k]] != 0;
      c.behind |= c.vertBehind[v];
    }
    c.slotVert[k] = v;
    for (int a = 0; a < 3; ++a) x[k][a] = c.eye[v][a];
    s[k][0] = constant ? double(*constant) : double(f.nodes[slot[k]].s);
  }
  mesh::monomials<3>(shape, x, c.field.map);
  double fm[8][1];
  mesh::monomials<1>(shape, s, fm);
  for (int k = 0; k < 8; ++k) c.field.field[k] = fm[k][0];
  double smin = s[0][0], smax = smin;
  for (int k = 1; k < 8; ++k) smin = std::min(smin, s[k][0]), smax = std::max(smax, s[k][0]);
  c.field.interval = f.pre->commonInterval(smin, smax);
  // Affine (a parallelepiped, a voxel, a wedge with parallel triangles): the
  // map's non-linear coefficients vanish, up to the rounding of the float
  // node positions (1e-6 of the linear ones: the reference coordinates along
  // a ray are then linear to about 1e-6 of the cell, which moves the colour
  // by 1e-6 of the optical depth's variation across the cell).
  double linear = 0, nonlinear = 0;
  for (int a = 0; a < 3; ++a) {
    for (int k = 1; k < 4; ++k) linear = std::max(linear, std::fabs(c.field.map[k][a]));
    for (int k = 4; k < 8; ++k) nonlinear = std::max(nonlinear, std::fabs(c.field.map[k][a]));
  }
  c.field.affine = nonlinear <= 1e-6 * linear;
  {
    // |J^-1| at the centre, bounded by the product of the two longest
    // columns over |det J| (the adjugate's entries), times the non-linear
    // coefficients' sum; the field's gradient by its coefficients' sum.
    const double centre[3] = {shape == mesh::CellShape::Prism ? 1.0 / 3 : 0.5, shape == mesh::CellShape::Prism ? 1.0 / 3 : 0.5, 0.5};
    double px[3], J[3][3];
    mesh::evalMap(c.field.map, centre, px, J);
    double col[3];
    for (int j = 0; j < 3; ++j) col[j] = std::sqrt(J[0][j] * J[0][j] + J[1][j] * J[1][j] + J[2][j] * J[2][j]);
    std::sort(col, col + 3);
    const double det = std::fabs(mesh::det3(J));
    double nl = 0;
    for (int a = 0; a < 3; ++a) {
      double sum = 0;
      for (int k = 4; k < 8; ++k) sum += std::fabs(c.field.map[k][a]);
      nl = std::max(nl, sum);
    }
    c.field.inverse = det > 0 ? 3 * col[1] * col[2] / det : 1e300;
    c.field.bend = 0.25 * c.field.inverse * nl;
    double g = 0;
    for (int k = 1; k < 8; ++k) g += std::fabs(c.field.field[k]);
    c.field.gradient = g;
  }
  const double(*corner)[3] = mesh::cornersOf(shape);

  auto edgeOf = [&](int p, int q, int& sign) {
    sign = c.vid[p] < c.vid[q] ? 1 : -1;
    if (sign < 0) std::swap(p, q);
    for (int i = 0; i < c.ne; ++i)
      if (c.edges[i].a == p && c.edges[i].b == q) return i;
    Edge& e = c.edges[c.ne];
    e.a = p, e.b = q;
    if (!c.vertBehind[p] && !c.vertBehind[q]) {  // (projected: both ends in front of the near plane)
      e.dx = I128(c.proj[q]->X) - I128(c.proj[p]->X);
      e.dy = I128(c.proj[q]->Y) - I128(c.proj[p]->Y);
      e.tie = (e.dy < 0 || (e.dy == 0 && e.dx > 0)) ? 1 : 0;
    }
    return c.ne++;
  };
  for (const auto& hf : kHexFaces) {
    // The face's distinct vertices in cyclic order, with their reference
    // coordinates (a node repeated in two slots: the mean of the two).
    int vert[4], n = 0;
    double ref[4][3] = {};
    int count[4] = {0, 0, 0, 0};
    for (int i = 0; i < 4; ++i) {
      const int v = c.slotVert[hf[i]];
      int j = 0;
      while (j < n && vert[j] != v) ++j;
      if (j == n) vert[n++] = v;
      for (int a = 0; a < 3; ++a) ref[j][a] += corner[hf[i]][a];
      ++count[j];
    }
    if (n < 3) continue;
    for (int j = 0; j < n; ++j)
      for (int a = 0; a < 3; ++a) ref[j][a] /= count[j];
    Face& fc = c.faces[c.nf++];
    fc.n = n;
    for (int j = 0; j < n; ++j) fc.edge[j] = edgeOf(vert[j], vert[(j + 1) % n], fc.sign[j]);
    // Canonical vertex order: a triangle by id (as a tetrahedron's face), a
    // patch from its smallest id towards the smaller neighbour.
    int order[4];
    if (n == 3) {
      for (int j = 0; j < 3; ++j) order[j] = j;
      std::sort(order, order + 3, [&](int p, int q) { return c.vid[vert[p]] < c.vid[vert[q]]; });
    } else {
      int m = 0;
      for (int j = 1; j < 4; ++j)
        if (c.vid[vert[j]] < c.vid[vert[m]]) m = j;
      const int dir = c.vid[vert[(m + 1) % 4]] < c.vid[vert[(m + 3) % 4]] ? 1 : 3;
      for (int j = 0; j < 4; ++j) order[j] = (m + dir * j) % 4;
    }
    for (int j = 0; j < n; ++j) {
      fc.vert[j] = vert[order[j]];
      for (int a = 0; a < 3; ++a) fc.ref[j][a] = ref[order[j]][a];
    }
    fc.front = true;
    for (int j = 0; j < n; ++j) fc.front &= !c.vertBehind[fc.vert[j]];
    if (n == 3 && fc.front) fc.plane = makeFacePlane<I128>(*c.proj[fc.vert[0]], *c.proj[fc.vert[1]], *c.proj[fc.vert[2]]);
  }
}

// Whether a patch's projection may fold over itself for some pixel of the
// box [x0, x1] x [y0, y1]: the Jacobian of the ray's 2D system changes sign
// over the patch. That Jacobian is affine in (u, v) and, for a ray of
// direction r, a triple product linear in r: its signs at the patch's
// corners for the rays through the box's corners decide.
bool mayFold(const FrameContext& f, const Cell& c, const Face& fc, int x0, int x1, int y0, int y1) {
  const double* E[4] = {c.eye[fc.vert[0]], c.eye[fc.vert[1]], c.eye[fc.vert[2]], c.eye[fc.vert[3]]};
  double b[3], cc[3], e[3];
  for (int a = 0; a < 3; ++a) {
    b[a] = E[1][a] - E[0][a];
    cc[a] = E[3][a] - E[0][a];
    e[a] = (E[0][a] - E[1][a]) + (E[2][a] - E[3][a]);
  }
  double scale = 0;
  for (int a = 0; a < 3; ++a) scale = std::max({scale, std::fabs(b[a]), std::fabs(cc[a])});
  const double tiny = 1e-12 * scale * scale;
  // The rays' directions (A, B, 1) over the box: A in [a0, a1], B in [b0, b1].
  const bool par = f.view->parallel();
  const double a0 = par ? 0 : f.view->rayA(double(x0)), a1 = par ? 0 : f.view->rayA(double(x1));
  const double b0 = par ? 0 : f.view->rayB(double(y1)), b1 = par ? 0 : f.view->rayB(double(y0));
  int pos = 0, neg = 0;
  for (int q = 0; q < 4; ++q) {
    double du[3], dv[3];
    for (int a = 0; a < 3; ++a) du[a] = b[a] + e[a] * double(q >> 1), dv[a] = cc[a] + e[a] * double(q & 1);
    // det[du, dv, r] = (du x dv) . r, linear in r: its range over the box.
    const double n[3] = {du[1] * dv[2] - du[2] * dv[1], du[2] * dv[0] - du[0] * dv[2], du[0] * dv[1] - du[1] * dv[0]};
    const double lo = n[2] + std::min(n[0] * a0, n[0] * a1) + std::min(n[1] * b0, n[1] * b1);
    const double hi = n[2] + std::max(n[0] * a0, n[0] * a1) + std::max(n[1] * b0, n[1] * b1);
    pos += hi > tiny;
    neg += lo < -tiny;
  }
  return pos && neg;
}

// The crossings of a pixel's ray with patch `fc` (at most two), from its
// canonical corners: the 2D system G(u, v) = 0 of the ray's offsets from the
// corners, reduced to a quadratic in u. Every cell sharing the patch runs
// exactly these operations on the same inputs.
int patchRoots(const Cell& c, const Face& fc, double A, double B, bool parallel, double u[2], double v[2], double d[2]) {
  double g[4][2], dep[4];
  for (int k = 0; k < 4; ++k) {
    const double* e = c.eye[fc.vert[k]];
    dep[k] = e[2];
    g[k][0] = parallel ? e[0] - A : e[0] - A * e[2];
    g[k][1] = parallel ? e[1] - B : e[1] - B * e[2];
  }
  const double ax = g[0][0], ay = g[0][1];
  const double bx = g[1][0] - g[0][0], by = g[1][1] - g[0][1];
  const double cx = g[3][0] - g[0][0], cy = g[3][1] - g[0][1];
  const double ex = (g[0][0] - g[1][0]) + (g[2][0] - g[3][0]), ey = (g[0][1] - g[1][1]) + (g[2][1] - g[3][1]);
  const double qa = cross2(bx, by, ex, ey), qb = cross2(ax, ay, ex, ey) + cross2(bx, by, cx, cy);
  const double qc = cross2(ax, ay, cx, cy);
  double us[2];
  int n = 0;
  if (qa == 0) {
    if (qb == 0) return 0;
    us[n++] = -qc / qb;
  } else {
    double disc = qb * qb - 4 * qa * qc;
    if (disc < 0) disc = 0;  // (a grazing ray: the double root)
    const double t = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
    us[n++] = t / qa;
    if (t != 0) us[n++] = qc / t;
  }
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const double uu = us[i];
    if (!std::isfinite(uu)) continue;
    const double dx = cx + ex * uu, dy = cy + ey * uu;
    double vv;
    if (std::fabs(dx) >= std::fabs(dy)) {
      if (dx == 0) continue;
      vv = -(ax + bx * uu) / dx;
    } else {
      vv = -(ay + by * uu) / dy;
    }
    u[m] = uu, v[m] = vv;
    d[m] = ((1 - uu) * (1 - vv)) * dep[0] + (uu * (1 - vv)) * dep[1] + (uu * vv) * dep[2] + ((1 - uu) * vv) * dep[3];
    ++m;
  }
  return m;
}

double outside(double u, double v) {
  return std::max({0.0, -u, u - 1}) + std::max({0.0, -v, v - 1});
}

void patchRef(const Face& fc, double u, double v, double r[3]) {
  const double w[4] = {(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v};
  for (int a = 0; a < 3; ++a) r[a] = w[0] * fc.ref[0][a] + w[1] * fc.ref[1][a] + w[2] * fc.ref[2][a] + w[3] * fc.ref[3][a];
}

// The eye-space point of depth d on the ray of pixel (A, B).
void rayPoint(double A, double B, double d, bool parallel, double p[3]) {
  p[0] = parallel ? A : A * d;
  p[1] = parallel ? B : B * d;
  p[2] = d;
}

// Triangle fc's normal (E1 - E0) x (E2 - E0) in eye space, its vertices in id
// order (the same operations from both cells sharing it).
void triangleNormal(const Cell& c, const Face& fc, double n[3]) {
  const double* E0 = c.eye[fc.vert[0]];
  const double* E1 = c.eye[fc.vert[1]];
  const double* E2 = c.eye[fc.vert[2]];
  double u[3], w[3];
  for (int a = 0; a < 3; ++a) u[a] = E1[a] - E0[a], w[a] = E2[a] - E0[a];
  n[0] = u[1] * w[2] - u[2] * w[1], n[1] = u[2] * w[0] - u[0] * w[2], n[2] = u[0] * w[1] - u[1] * w[0];
}

// Where the ray of pixel (A, B) meets triangle fc's plane in eye space.
double trianglePlaneDepth(const Cell& c, const Face& fc, double A, double B, bool parallel) {
  const double* E0 = c.eye[fc.vert[0]];
  double n[3];
  triangleNormal(c, fc, n);
  // Points of the ray: (A, B, d) or (A d, B d, d).
  const double o[3] = {parallel ? A : 0.0, parallel ? B : 0.0, 0.0};
  const double dir[3] = {parallel ? 0.0 : A, parallel ? 0.0 : B, 1.0};
  const double den = n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2];
  return (n[0] * (E0[0] - o[0]) + n[1] * (E0[1] - o[1]) + n[2] * (E0[2] - o[2])) / den;
}

// Reference coordinates of eye point p on triangle fc: barycentric in the
// plane (from the largest projection of its normal), then Newton's method on
// the cell's map (exact already for a wedge's triangles).
void triangleRef(const Cell& c, const Face& fc, const double p[3], double r[3]) {
  const double* E0 = c.eye[fc.vert[0]];
  const double* E1 = c.eye[fc.vert[1]];
  const double* E2 = c.eye[fc.vert[2]];
  double u[3], w[3], q[3];
  for (int a = 0; a < 3; ++a) u[a] = E1[a] - E0[a], w[a] = E2[a] - E0[a], q[a] = p[a] - E0[a];
  const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
  int k = 0;
  if (std::fabs(n[1]) > std::fabs(n[k])) k = 1;
  if (std::fabs(n[2]) > std::fabs(n[k])) k = 2;
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const double det = u[i] * w[j] - u[j] * w[i];
  double l1 = 0, l2 = 0;
  if (det != 0) {
    l1 = (q[i] * w[j] - q[j] * w[i]) / det;
    l2 = (u[i] * q[j] - u[j] * q[i]) / det;
  }
  for (int a = 0; a < 3; ++a) r[a] = (1 - l1 - l2) * fc.ref[0][a] + l1 * fc.ref[1][a] + l2 * fc.ref[2][a];
  double guess[3] = {r[0], r[1], r[2]};
  if (!mesh::invertMap(c.field.map, p, r)) std::copy(guess, guess + 3, r);
}

// The winding number of front face fc's projected boundary around pixel
// (x, y): the row computation of scanUnclipped for one pixel (the same
// exact decisions, so a clipped cell and its unclipped neighbour agree).
int windingAt(const Cell& c, const Face& fc, int x, int y) {
  const I128 py = I128(y) * kOne, px = I128(x) * kOne;
  int w = 0;
  for (int j = 0; j < fc.n; ++j) {
    const Edge& ed = c.edges[fc.edge[j]];
    const I128 Ya = c.proj[ed.a]->Y, Yb = c.proj[ed.b]->Y;
    const int val = (Ya <= py && py < Yb) ? 1 : (Yb <= py && py < Ya) ? -1 : 0;
    if (!val) continue;
    const bool bit = ed.dx * (py - Ya) - ed.dy * (px - I128(c.proj[ed.a]->X)) + ed.tie > 0;
    if (val > 0 ? bit : !bit) w += fc.sign[j] * val;
  }
  return w;
}

// The one crossing of pixel (x, y)'s ray with face fc where its winding
// number is +-1: a triangle merges by its screen-space plane's depth, exactly
// a tetrahedron's face's (the span kernel's, from the snapped screen
// positions), and integrates from its plane's depth in eye space; a patch
// gives its root nearest the patch. False: the patch has no root there.
bool crossingAt(const Cell& c, const Face& fc, int x, int y, double A, double B, bool parallel, Crossing& q) {
  if (fc.n == 3) {
    const double h = fc.plane.rowH(y) + fc.plane.hgx * fc.plane.dx(x);
    q.key = parallel ? h : 1.0 / h;
    q.d = trianglePlaneDepth(c, fc, A, B, parallel);
    if (!std::isfinite(q.d)) q.d = q.key;
    double p[3];
    rayPoint(A, B, q.d, parallel, p);
    triangleRef(c, fc, p, q.r);
    return true;
  }
  double u[2], v[2], d[2];
  const int roots = patchRoots(c, fc, A, B, parallel, u, v, d);
  if (!roots) return false;
  const int best = roots == 2 && outside(u[1], v[1]) < outside(u[0], v[0]) ? 1 : 0;
  q.d = q.key = d[best];
  patchRef(fc, u[best], v[best], q.r);
  return true;
}

// Pairs the sorted crossings of one pixel into segments.
void emitCrossings(const FrameContext& f, const Cell& c, Crossing* x, int n, int px, int py, double A, double B,
                   std::vector<RaySegment>& out, ScanCounters& counters) {
  for (int i = 1; i < n; ++i)  // (a few crossings: insertion sort)
    for (int j = i; j > 0 && x[j - 1].d > x[j].d; --j) std::swap(x[j - 1], x[j]);
  const bool parallel = f.view->parallel();
  const double ray = parallel ? 1.0 : std::sqrt((1.0 + A * A) + B * B);
  for (int i = 0; i + 1 < n; i += 2) {
    const float zin = float(x[i].key), zout = float(x[i + 1].key);
    if (!(zin < zout)) continue;  // no length: no segment
    NativeSegment s;
    s.dIn = x[i].d, s.dOut = x[i + 1].d;
    std::copy(x[i].r, x[i].r + 3, s.rIn);
    std::copy(x[i + 1].r, x[i + 1].r + 3, s.rOut);
    if (f.spans->geom && !f.spans->geom->plain(size_t(py) * size_t(f.view->width()) + size_t(px), x[i + 1].key)) {
      emitNativeSurface(f, c.field, s, x[i].key, x[i + 1].key, px, py, A, B, ray, out, counters);  // (native_surface.cpp)
      continue;
    }
    float rgba[4];
    integrateNative(*f.pre, c.field, s, A, B, parallel, ray, rgba);
    out.push_back({packPixel(uint32_t(px), uint32_t(py)), zin, zout, rgba[0], rgba[1], rgba[2], rgba[3]});
    ++counters.segments;
  }
}

// Cells in front of the near plane: exact coverage by spans.
void scanUnclipped(const FrameContext& f, const Cell& c, const Footprint& fp, const RowBands& rows,
                   std::vector<RaySegment>& out, ScanCounters& counters) {
  const int x0 = int(fp.x0), x1 = int(fp.x1), y0 = int(fp.y0), y1 = int(fp.y1);
  const int n = x1 - x0 + 1;
  const bool parallel = f.view->parallel();
  bool anyFold = false;
  bool fold[6];
  for (int i = 0; i < c.nf; ++i) anyFold |= fold[i] = c.faces[i].n == 4 && mayFold(f, c, c.faces[i], x0, x1, y0, y1);
  const int ne = c.ne;
  // int64 is exact while the cell's screen box stays below 2^13 pixels (as for tetrahedra).
  constexpr int64_t lim = int64_t(1) << (13 + view::kFixedShift);
  const bool small = fp.maxX - fp.minX <= lim && fp.maxY - fp.minY <= lim;
  int bandEnd = rows.bandEnd(rows.next(y0));
  for (int y = rows.next(y0); y <= y1; ++y) {
    if (y > bandEnd) {
      y = rows.next(y);
      if (y > y1) break;
      bandEnd = rows.bandEnd(y);
    }
    const I128 py = I128(y) * kOne, px0 = I128(x0) * kOne;
    const int64_t py64 = int64_t(y) * kOne, px064 = int64_t(x0) * kOne;
    // Each straddling edge adds +1 (upward, pixel centre to its left) or -1
    // (downward, to its right) to its faces' winding, for k < brk.
    int val[12], brk[12];
    int w[6] = {0, 0, 0, 0, 0, 0};
    int events[12], m = 0;
    for (int e = 0; e < ne; ++e) {
      const Edge& ed = c.edges[e];
      const int64_t Ya = c.proj[ed.a]->Y, Yb = c.proj[ed.b]->Y;
      val[e] = (Ya <= py64 && py64 < Yb) ? 1 : (Yb <= py64 && py64 < Ya) ? -1 : 0;
      if (!val[e]) continue;
      // The bit at x0 + k is cst + k sx > 0; left of an upward edge while
      // it holds, right of a downward one until it flips.
      if (small) {
        const int64_t dx = int64_t(ed.dx), dy = int64_t(ed.dy);
        const int64_t cst = dx * (py64 - Ya) - dy * (px064 - c.proj[ed.a]->X) + ed.tie, sx = -dy * kOne;
        const int64_t b = val[e] > 0 ? (cst > 0 ? ceilDiv<int64_t>(cst, -sx) : 0) : (cst > 0 ? 0 : floorDiv<int64_t>(-cst, sx) + 1);
        brk[e] = int(std::min<int64_t>(b, n));
      } else {
        const I128 cst = ed.dx * (py - I128(Ya)) - ed.dy * (px0 - I128(c.proj[ed.a]->X)) + ed.tie, sx = -ed.dy * kOne;
        const I128 b = val[e] > 0 ? (cst > 0 ? ceilDiv<I128>(cst, -sx) : I128(0)) : (cst > 0 ? I128(0) : floorDiv<I128>(-cst, sx) + 1);
        brk[e] = int(std::min<I128>(b, n));
      }
      if (brk[e] > 0) {
        events[m++] = e;
      }
    }
    for (int i = 0; i < c.nf; ++i) {
      const Face& fc = c.faces[i];
      for (int j = 0; j < fc.n; ++j)
        if (val[fc.edge[j]] && brk[fc.edge[j]] > 0) w[i] += fc.sign[j] * val[fc.edge[j]];
    }
    for (int i = 1; i < m; ++i)  // (a few edges: insertion sort)
      for (int j = i; j > 0 && brk[events[j - 1]] > brk[events[j]]; --j) std::swap(events[j - 1], events[j]);
    int k = 0;
    for (int t = 0; t <= m; ++t) {
      const int next = t < m ? brk[events[t]] : n;
      if (next > k) {
        bool active = anyFold;
        for (int i = 0; i < c.nf; ++i) active |= w[i] != 0;
        if (active) {
          for (int x = x0 + k; x < x0 + next; ++x) {
            const double A = f.view->rayA(double(x)), B = f.view->rayB(double(y));
            Crossing cr[12];
            int nc = 0;
            for (int i = 0; i < c.nf; ++i) {
              const Face& fc = c.faces[i];
              if (w[i]) {  // one crossing
                nc += crossingAt(c, fc, x, y, A, B, parallel, cr[nc]);
                continue;
              }
              if (!fold[i]) continue;
              double u[2], v[2], d[2];
              const int roots = patchRoots(c, fc, A, B, parallel, u, v, d);
              if (roots == 2 && outside(u[0], v[0]) == 0 && outside(u[1], v[1]) == 0) {
                for (int r = 0; r < 2; ++r) {  // a fold: in and out through the same patch
                  Crossing& q = cr[nc++];
                  q.d = q.key = d[r];
                  patchRef(fc, u[r], v[r], q.r);
                }
              }
            }
            if (nc >= 2) emitCrossings(f, c, cr, nc, x, y, A, B, out, counters);
          }
        }
        k = next;
      }
      if (t < m) {
        const int e = events[t];
        for (int i = 0; i < c.nf; ++i) {
          const Face& fc = c.faces[i];
          for (int j = 0; j < fc.n; ++j)
            if (fc.edge[j] == e) w[i] -= fc.sign[j] * val[e];
        }
      }
    }
  }
}

// Cells crossing the near plane (the camera inside or next to the mesh):
// each face's crossings in floating point, those in front of the near
// plane kept; an odd count means the ray starts inside the cell.
void scanClipped(const FrameContext& f, const Cell& c, const RowBands& rows, std::vector<RaySegment>& out,
                 ScanCounters& counters) {
  const view::ViewTransform& vt = *f.view;
  const double nearD = vt.nearDepth();
  const bool parallel = vt.parallel();
  // The screen box of the cell's part in front of the plane: its vertices in
  // front and the points where segments between vertices cross the plane.
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  auto extend = [&](const double* e) {
    double u, v;
    vt.toScreen({e[0], e[1], e[2]}, u, v);
    lo[0] = std::min(lo[0], u), hi[0] = std::max(hi[0], u), lo[1] = std::min(lo[1], v), hi[1] = std::max(hi[1], v);
  };
  for (int i = 0; i < c.nv; ++i) {
    if (c.eye[i][2] >= nearD) extend(c.eye[i]);
    for (int j = 0; j < c.nv; ++j) {
      if (!(c.eye[i][2] >= nearD) || c.eye[j][2] >= nearD) continue;
      const double t = (nearD - c.eye[i][2]) / (c.eye[j][2] - c.eye[i][2]);
      double p[3];
      for (int a = 0; a < 3; ++a) p[a] = c.eye[i][a] + t * (c.eye[j][a] - c.eye[i][a]);
      p[2] = nearD;
      extend(p);
    }
  }
  if (!(lo[0] <= hi[0])) return;
  const int x0 = std::max(0, int(std::ceil(lo[0]))), x1 = std::min(vt.width() - 1, int(std::floor(hi[0])));
  const int y0 = std::max(0, int(std::ceil(lo[1]))), y1 = std::min(vt.height() - 1, int(std::floor(hi[1])));
  for (int y = rows.next(y0); y <= y1; y = rows.next(y + 1)) {
    for (int x = x0; x <= x1; ++x) {
      const double A = vt.rayA(double(x)), B = vt.rayB(double(y));
      Crossing cr[13];
      int nc = 1;  // cr[0]: the near plane, if the ray starts inside
      for (int i = 0; i < c.nf; ++i) {
        const Face& fc = c.faces[i];
        if (fc.front) {
          // A face wholly in front: the unclipped path's exact decision and depths.
          if (windingAt(c, fc, x, y) && crossingAt(c, fc, x, y, A, B, parallel, cr[nc]) && cr[nc].d > nearD) ++nc;
          continue;
        }
        if (fc.n == 3) {
          // The ray against the triangle's plane in eye space.
          const double d = trianglePlaneDepth(c, fc, A, B, parallel);
          if (!std::isfinite(d)) continue;
          double nrm[3];
          triangleNormal(c, fc, nrm);
          double p[3];
          rayPoint(A, B, d, parallel, p);
          // Inside: the three sub-triangles' normals agree with the face's.
          bool inside = true;
          for (int s = 0; s < 3 && inside; ++s) {
            const double* P = c.eye[fc.vert[s]];
            const double* Q = c.eye[fc.vert[(s + 1) % 3]];
            double a[3], b[3];
            for (int k = 0; k < 3; ++k) a[k] = Q[k] - P[k], b[k] = p[k] - P[k];
            const double cr3[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
            inside = cr3[0] * nrm[0] + cr3[1] * nrm[1] + cr3[2] * nrm[2] >= 0;
          }
          if (!inside || !(d > nearD)) continue;
          Crossing& q = cr[nc++];
          q.d = q.key = d;
          triangleRef(c, fc, p, q.r);
          continue;
        }
        double u[2], v[2], d[2];
        const int roots = patchRoots(c, fc, A, B, parallel, u, v, d);
        for (int r = 0; r < roots; ++r) {
          if (outside(u[r], v[r]) > 0 || !(d[r] > nearD)) continue;
          Crossing& q = cr[nc++];
          q.d = q.key = d[r];
          patchRef(fc, u[r], v[r], q.r);
        }
      }
      Crossing* first = cr + 1;
      int count = nc - 1;
      if (count % 2) {  // the ray starts inside the cell: at the near plane
        cr[0].d = cr[0].key = nearD;
        double p[3];
        rayPoint(A, B, nearD, parallel, p);
        cr[0].r[0] = cr[0].r[1] = c.field.shape == int(mesh::CellShape::Prism) ? 1.0 / 3 : 0.5;
        cr[0].r[2] = 0.5;
        if (!mesh::invertMap(c.field.map, p, cr[0].r)) continue;
        first = cr, ++count;
      }
      if (count >= 2) emitCrossings(f, c, first, count, x, y, A, B, out, counters);
    }
  }
}

}  // namespace

Footprint nativeFootprint(const FrameContext& f, const uint32_t slot[8]) {
  Footprint b;
  int nbehind = 0;
  for (int k = 0; k < 8; ++k) nbehind += f.behind[slot[k]];
  if (nbehind == 8) return b;
  if (nbehind > 0) {
    b.kind = Footprint::Clipped;
    return b;
  }
  b.minX = f.proj[slot[0]].X, b.maxX = b.minX, b.minY = f.proj[slot[0]].Y, b.maxY = b.minY;
  for (int k = 1; k < 8; ++k) {
    const auto& p = f.proj[slot[k]];
    b.minX = std::min(b.minX, p.X), b.maxX = std::max(b.maxX, p.X);
    b.minY = std::min(b.minY, p.Y), b.maxY = std::max(b.maxY, p.Y);
  }
  b.x0 = std::max<int64_t>(0, ceilDiv(b.minX, kOne)), b.x1 = std::min<int64_t>(f.view->width() - 1, floorDiv(b.maxX, kOne));
  b.y0 = std::max<int64_t>(0, ceilDiv(b.minY, kOne)), b.y1 = std::min<int64_t>(f.view->height() - 1, floorDiv(b.maxY, kOne));
  if (b.x0 <= b.x1 && b.y0 <= b.y1) b.kind = Footprint::Box;
  return b;
}

void scanConvertNative(const FrameContext& f, const uint32_t slot[8], int vtkType, const float* constant,
                       const RowBands& rows, std::vector<RaySegment>& out, ScanCounters& counters) {
  ++counters.cells;
  const Footprint fp = nativeFootprint(f, slot);
  if (fp.kind == Footprint::Culled) {
    ++counters.culled;
    return;
  }
  if (fp.kind == Footprint::Box && rows.next(int(fp.y0)) > fp.y1) {
    ++counters.skipped;
    return;
  }
  ++counters.setups;
  if (rows.all() || (fp.kind == Footprint::Box && rows.owns(int(fp.y0))) || (fp.kind == Footprint::Clipped && rows.index == 0))
    ++counters.primary;
  Cell c;
  setUp(f, slot, vtkType, constant, c);
  if (fp.kind == Footprint::Clipped) {
    ++counters.clipped;
    scanClipped(f, c, rows, out, counters);
    return;
  }
  scanUnclipped(f, c, fp, rows, out, counters);
}

}  // namespace tetvr::render
