#include "reference/cell_reference.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace tetvr::test {
namespace {

std::atomic<unsigned long long> g_inversions{0}, g_fallbacks{0}, g_missed{0}, g_depthLimited{0}, g_overlaps{0};

// ---------------------------------------------------------------------------
// Shape functions (VTK's, in VTK's node order) and their derivatives
// dN[i][k] = dN_i / dxi_k. Returns the node count.
int shapeFunctions(int type, Vec3 p, double N[8], double dN[8][3]) {
  const double r = p.x, s = p.y, t = p.z;
  switch (type) {
    case 10: {
      N[0] = 1 - r - s - t, N[1] = r, N[2] = s, N[3] = t;
      const double d[4][3] = {{-1, -1, -1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) dN[i][k] = d[i][k];
      return 4;
    }
    case 11:
    case 12: {
      // Corner (r, s, t) of each node: the hexahedron goes round each face,
      // the voxel counts in binary (x fastest).
      static const int hexCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                          {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
      static const int voxCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                          {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
      const auto& c = type == 12 ? hexCorner : voxCorner;
      for (int i = 0; i < 8; ++i) {
        const double a = c[i][0] ? r : 1 - r, b = c[i][1] ? s : 1 - s, g = c[i][2] ? t : 1 - t;
        const double da = c[i][0] ? 1 : -1, db = c[i][1] ? 1 : -1, dg = c[i][2] ? 1 : -1;
        N[i] = a * b * g;
        dN[i][0] = da * b * g, dN[i][1] = a * db * g, dN[i][2] = a * b * dg;
      }
      return 8;
    }
    case 13: {
      const double l = 1 - r - s, tm = 1 - t;
      N[0] = l * tm, N[1] = r * tm, N[2] = s * tm, N[3] = l * t, N[4] = r * t, N[5] = s * t;
      const double d[6][3] = {{-tm, -tm, -l}, {tm, 0, -r}, {0, tm, -s}, {-t, -t, l}, {t, 0, r}, {0, t, s}};
      for (int i = 0; i < 6; ++i)
        for (int k = 0; k < 3; ++k) dN[i][k] = d[i][k];
      return 6;
    }
    case 14: {
      const double rm = 1 - r, sm = 1 - s, tm = 1 - t;
      N[0] = rm * sm * tm, N[1] = r * sm * tm, N[2] = r * s * tm, N[3] = rm * s * tm, N[4] = t;
      const double d[5][3] = {{-sm * tm, -rm * tm, -rm * sm},
                              {sm * tm, -r * tm, -r * sm},
                              {s * tm, r * tm, -r * s},
                              {-s * tm, rm * tm, -rm * s},
                              {0, 0, 1}};
      for (int i = 0; i < 5; ++i)
        for (int k = 0; k < 3; ++k) dN[i][k] = d[i][k];
      return 5;
    }
    default:
      throw std::invalid_argument("cell reference: unsupported VTK cell type " + std::to_string(type));
  }
}

// The reference cell's centre, and a point of it for each point of the
// unit cube (the cube collapsed onto the simplex parts), for Newton's starts.
Vec3 referenceCentre(int type) {
  switch (type) {
    case 10: return {0.25, 0.25, 0.25};
    case 13: return {1.0 / 3, 1.0 / 3, 0.5};
    case 14: return {0.5, 0.5, 0.3};
    default: return {0.5, 0.5, 0.5};
  }
}
Vec3 fromUnitCube(int type, Vec3 u) {
  if (type == 10) return {u.x * (1 - u.y) * (1 - u.z), u.y * (1 - u.z), u.z};
  if (type == 13) return {u.x * (1 - u.y), u.y, u.z};
  return u;
}

// How far xi lies outside the reference cell (0 inside).
double outsideBy(int type, Vec3 xi) {
  double o = 0;
  for (int k = 0; k < 3; ++k) o = std::max(o, -xi[k]);
  if (type == 10) return std::max(o, xi.x + xi.y + xi.z - 1);
  if (type == 13) return std::max({o, xi.x + xi.y - 1, xi.z - 1});
  return std::max({o, xi.x - 1, xi.y - 1, xi.z - 1});
}

struct MapAt {
  Vec3 x;
  Vec3 col[3];  // Jacobian columns dx/dxi_k
  double s;
  Vec3 ds;  // dS/dxi
};
MapAt evaluateMap(const RefCell& c, Vec3 xi, bool withScalar) {
  double N[8], dN[8][3];
  const int n = shapeFunctions(c.type, xi, N, dN);
  MapAt m{};
  m.s = 0;
  for (int i = 0; i < n; ++i) {
    m.x = m.x + N[i] * c.x[size_t(i)];
    for (int k = 0; k < 3; ++k) m.col[k] = m.col[k] + dN[i][k] * c.x[size_t(i)];
    if (withScalar) {
      m.s += N[i] * c.s[size_t(i)];
      for (int k = 0; k < 3; ++k) m.ds[k] += dN[i][k] * c.s[size_t(i)];
    }
  }
  return m;
}

// Solves [c0 c1 c2] w = b by Cramer's rule; false if singular.
bool solve3(const Vec3 col[3], Vec3 b, Vec3& w) {
  const double det = dot(col[0], cross(col[1], col[2]));
  if (!(std::fabs(det) > 1e-300) || !std::isfinite(det)) return false;
  w = Vec3(dot(b, cross(col[1], col[2])), dot(col[0], cross(b, col[2])), dot(col[0], cross(col[1], b))) * (1.0 / det);
  return true;
}

struct CellBox {
  Vec3 lo, hi;
  double size;
};
CellBox cellBox(const RefCell& c) {
  Bounds b;
  for (auto& p : c.x) b.extend(p);
  return {b.lo, b.hi, std::max(b.diagonal(), 1e-300)};
}

// Newton's method with a backtracking line search on |x(xi) - p|. True when
// the Newton step (the error estimate) fell below 1e-13, or the residual to
// rounding: xi then solves x(xi) = p to 1e-13 or better.
bool newtonInvert(const RefCell& c, Vec3 p, Vec3& xi, double scale) {
  MapAt m = evaluateMap(c, xi, false);  // the map and its Jacobian at xi
  Vec3 F = m.x - p;
  double fn = length(F);
  for (int it = 0; it < 100; ++it) {
    if (fn <= 1e-16 * scale) return true;
    Vec3 step;
    if (!solve3(m.col, F, step)) return false;
    if (std::max({std::fabs(step.x), std::fabs(step.y), std::fabs(step.z)}) < 1e-13) {
      xi = xi - step;  // the Newton step estimates the error: converged
      return true;
    }
    double lam = 1;
    Vec3 xn;
    MapAt mn;
    for (;;) {
      xn = xi - lam * step;
      mn = evaluateMap(c, xn, false);
      if (length(mn.x - p) < fn || lam < 1e-3) break;
      lam *= 0.5;
    }
    xi = xn, m = mn, F = mn.x - p, fn = length(F);
    if (!std::isfinite(fn) || std::max({std::fabs(xi.x), std::fabs(xi.y), std::fabs(xi.z)}) > 1e3) return false;
  }
  return fn <= 1e-12 * scale;
}

enum class Located { Inside, Outside, Failed };
// Finds xi with x(xi) = p: Newton from the guess, then (when that fails or
// lands outside but near the cell) from 27 starts over the reference cell.
// Inside: xi is in the reference cell (up to tol); Outside: xi solves the
// map but lies outside; Failed: no start converged.
Located locate(const RefCell& c, Vec3 p, Vec3& xi, Vec3 guess, double scale, double tol) {
  ++g_inversions;
  Vec3 x = guess;
  const bool ok = newtonInvert(c, p, x, scale);
  if (ok && outsideBy(c.type, x) <= tol) {
    xi = x;
    return Located::Inside;
  }
  // A preimage well outside: p is outside (the maps here do not fold).
  if (ok && outsideBy(c.type, x) > 0.5) {
    xi = x;
    return Located::Outside;
  }
  ++g_fallbacks;
  bool any = ok;
  Vec3 best = x;
  for (int k = 0; k < 27; ++k) {
    Vec3 y = fromUnitCube(c.type, Vec3((1 + 2 * (k % 3)) / 6.0, (1 + 2 * (k / 3 % 3)) / 6.0, (1 + 2 * (k / 9)) / 6.0));
    if (!newtonInvert(c, p, y, scale)) continue;
    if (outsideBy(c.type, y) <= tol) {
      xi = y;
      return Located::Inside;
    }
    if (!any || outsideBy(c.type, y) < outsideBy(c.type, best)) best = y;
    any = true;
  }
  if (!any) return Located::Failed;
  xi = best;
  return Located::Outside;
}

bool insideCell(const RefCell& c, const CellBox& box, Vec3 p) {
  const double pad = 1e-9 * box.size;
  for (int k = 0; k < 3; ++k)
    if (p[k] < box.lo[k] - pad || p[k] > box.hi[k] + pad) return false;  // outside the nodes' hull
  Vec3 xi;
  return locate(c, p, xi, referenceCentre(c.type), box.size, 1e-12) == Located::Inside;
}

// ---------------------------------------------------------------------------
// Faces: the images of the reference cell's faces, VTK's lists.
struct FaceList {
  int tris[4][3];
  int ntris;
  int quads[6][4];
  int nquads;
};
const FaceList& faces(int type) {
  static const FaceList tet{{{0, 1, 3}, {1, 2, 3}, {2, 0, 3}, {0, 2, 1}}, 4, {}, 0};
  static const FaceList vox{{}, 0, {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}}, 6};
  static const FaceList hex{{}, 0, {{0, 4, 7, 3}, {1, 2, 6, 5}, {0, 1, 5, 4}, {3, 7, 6, 2}, {0, 3, 2, 1}, {4, 5, 6, 7}}, 6};
  static const FaceList wedge{{{0, 1, 2}, {3, 4, 5}}, 2, {{0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}}, 3};
  static const FaceList pyr{{{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}}, 4, {{0, 1, 2, 3}}, 1};
  switch (type) {
    case 10: return tet;
    case 11: return vox;
    case 12: return hex;
    case 13: return wedge;
    case 14: return pyr;
    default: throw std::invalid_argument("cell reference: unsupported VTK cell type " + std::to_string(type));
  }
}

// Crossings are candidates only (the inside of every interval is decided by
// inverting the map), so they are accepted generously: a spurious one merely
// splits an interval; only a lost one could do harm.
constexpr double kAcceptUv = 1e-7;

void triangleCrossing(Vec3 a, Vec3 b, Vec3 c, const Ray& ray, std::vector<double>& ts) {
  const Vec3 e1 = b - a, e2 = c - a;
  const double area = length(cross(e1, e2));
  const Vec3 pv = cross(ray.dir, e2);
  const double det = dot(e1, pv);
  if (!(area > 0) || std::fabs(det) <= 1e-15 * area) return;  // degenerate, or the ray in its plane (measure zero)
  const Vec3 tv = ray.origin - a, qv = cross(tv, e1);
  const double u = dot(tv, pv) / det, v = dot(ray.dir, qv) / det;
  if (u < -kAcceptUv || v < -kAcceptUv || u + v > 1 + kAcceptUv) return;
  ts.push_back(dot(e2, qv) / det);
}

inline double cross2(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

// Real roots of a x^2 + b x + c in the stable form; none when a = b = 0.
int quadraticRoots(double a, double b, double c, double r[2]) {
  if (a == 0) {
    if (b == 0) return 0;
    r[0] = -c / b;
    return 1;
  }
  double disc = b * b - 4 * a * c;
  if (disc < 0) {
    if (disc < -1e-12 * (b * b + std::fabs(4 * a * c))) return 0;
    disc = 0;  // a tangent ray, rounded below zero
  }
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  if (q == 0) {
    r[0] = 0;
    return 1;
  }
  r[0] = q / a, r[1] = c / q;
  return 2;
}

// The ray against the bilinear patch P(u,v) = (1-u)(1-v) p0 + u(1-v) p1 +
// u v p2 + (1-u) v p3. In the plane across the ray (basis e1, e2) the patch
// becomes a 2D bilinear map Q(u,v) = q0 + u E + v F + u v G and the crossings
// are its zeros: eliminating u gives a quadratic in v, eliminating v one in
// u; every root is refined by 2D Newton steps and kept only if |Q| is ~0.
void bilinearCrossings(const Vec3 p[4], const Ray& ray, std::vector<double>& ts) {
  const Vec3 d = ray.dir;
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::fabs(d[k]) < std::fabs(d[axis])) axis = k;
  Vec3 ax;
  ax[axis] = 1;
  const Vec3 e1 = normalize(cross(d, ax)), e2 = cross(d, e1);
  double qx[4], qy[4], size = 0;
  for (int i = 0; i < 4; ++i) {
    qx[i] = dot(p[i] - ray.origin, e1), qy[i] = dot(p[i] - ray.origin, e2);
    size = std::max(size, length(p[i] - p[0]));
  }
  if (!(size > 0)) return;
  const double Ex = qx[1] - qx[0], Ey = qy[1] - qy[0], Fx = qx[3] - qx[0], Fy = qy[3] - qy[0];
  const double Gx = qx[0] - qx[1] + qx[2] - qx[3], Gy = qy[0] - qy[1] + qy[2] - qy[3];
  auto Q = [&](double u, double v, double& x, double& y) {
    x = qx[0] + u * Ex + v * Fx + u * v * Gx;
    y = qy[0] + u * Ey + v * Fy + u * v * Gy;
  };
  auto accept = [&](double u, double v) {
    for (int it = 0; it < 6; ++it) {
      double x, y;
      Q(u, v, x, y);
      const double jux = Ex + v * Gx, juy = Ey + v * Gy, jvx = Fx + u * Gx, jvy = Fy + u * Gy;
      const double det = cross2(jux, juy, jvx, jvy);
      if (!(std::fabs(det) > 1e-300)) break;
      const double du = cross2(x, y, jvx, jvy) / det, dv = cross2(jux, juy, x, y) / det;
      if (!std::isfinite(du) || !std::isfinite(dv)) break;
      u -= du, v -= dv;
    }
    if (!(u >= -kAcceptUv && u <= 1 + kAcceptUv && v >= -kAcceptUv && v <= 1 + kAcceptUv)) return;
    double x, y;
    Q(u, v, x, y);
    if (!(std::hypot(x, y) <= 1e-9 * size)) return;
    const Vec3 P = ((1 - u) * (1 - v)) * p[0] + (u * (1 - v)) * p[1] + (u * v) * p[2] + ((1 - u) * v) * p[3];
    ts.push_back(dot(P - ray.origin, d));
  };
  double r[2];
  // Eliminate u: cross(q0 + v F, E + v G) = 0.
  int n = quadraticRoots(cross2(Fx, Fy, Gx, Gy), cross2(qx[0], qy[0], Gx, Gy) + cross2(Fx, Fy, Ex, Ey),
                         cross2(qx[0], qy[0], Ex, Ey), r);
  for (int i = 0; i < n; ++i) {
    const double v = r[i];
    if (!(v >= -0.01 && v <= 1.01)) continue;
    const double dx = Ex + v * Gx, dy = Ey + v * Gy, nx = qx[0] + v * Fx, ny = qy[0] + v * Fy;
    const double dd = dx * dx + dy * dy;
    accept(dd > 0 ? -(nx * dx + ny * dy) / dd : 0.5, v);
  }
  // Eliminate v: cross(q0 + u E, F + u G) = 0.
  n = quadraticRoots(cross2(Ex, Ey, Gx, Gy), cross2(qx[0], qy[0], Gx, Gy) + cross2(Ex, Ey, Fx, Fy),
                     cross2(qx[0], qy[0], Fx, Fy), r);
  for (int i = 0; i < n; ++i) {
    const double u = r[i];
    if (!(u >= -0.01 && u <= 1.01)) continue;
    const double dx = Fx + u * Gx, dy = Fy + u * Gy, nx = qx[0] + u * Ex, ny = qy[0] + u * Ey;
    const double dd = dx * dx + dy * dy;
    accept(u, dd > 0 ? -(nx * dx + ny * dy) / dd : 0.5);
  }
}

// Labels [a, b] (no face crossing inside it) by the inside test at its
// quarter points; if they disagree a crossing was lost: it is found by
// bisection on the inside test and both sides are labelled again.
void classify(const RefCell& c, const CellBox& box, const Ray& ray, double a, double b, int depth,
              std::vector<RayInterval>& out) {
  const double tq[3] = {a + 0.25 * (b - a), a + 0.5 * (b - a), a + 0.75 * (b - a)};
  bool in[3];
  for (int k = 0; k < 3; ++k) in[k] = insideCell(c, box, ray.origin + tq[k] * ray.dir);
  if ((in[0] == in[1] && in[1] == in[2]) || depth >= 8) {
    if (in[1]) {
      if (!out.empty() && out.back().t1 == a) out.back().t1 = b;
      else out.push_back({a, b});
    }
    return;
  }
  ++g_missed;
  const int k = in[0] != in[1] ? 0 : 1;
  double lo = tq[k], hi = tq[k + 1];
  const bool inLo = in[k];
  for (int it = 0; it < 200 && hi - lo > 1e-15 * (std::fabs(lo) + std::fabs(hi)); ++it) {
    const double m = 0.5 * (lo + hi);
    (insideCell(c, box, ray.origin + m * ray.dir) == inLo ? lo : hi) = m;
  }
  const double cut = 0.5 * (lo + hi);
  classify(c, box, ray, a, cut, depth + 1, out);
  classify(c, box, ray, cut, b, depth + 1, out);
}

// ---------------------------------------------------------------------------
// Integration. On [a, b] the 8-node Gauss-Legendre rule gives the optical
// depth d = int tau, and the colour int c tau exp(-D(t)) dt with D(t) at each
// node from the integral of tau's interpolating polynomial (collocation):
// exact for polynomial tau and c of modest degree, error O(h^9) for smooth ones.
constexpr int kNodes = 8;
struct GaussCollocation {
  double x[kNodes], w[kNodes], S[kNodes][kNodes];  // S[i][j] = int_{-1}^{x_i} l_j
  GaussCollocation() {
    long double X[kNodes], W[kNodes];
    for (int i = 0; i < kNodes; ++i) {
      long double z = std::cos(M_PI * (i + 0.75) / (kNodes + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        long double p0 = 1, p1 = z;
        for (int k = 2; k <= kNodes; ++k) {
          const long double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
          p0 = p1, p1 = p2;
        }
        dp = kNodes * (z * p1 - p0) / (z * z - 1);
        const long double dz = p1 / dp;
        z -= dz;
        if (std::fabs(double(dz)) < 1e-19) break;
      }
      X[kNodes - 1 - i] = z;
      W[kNodes - 1 - i] = 2 / ((1 - z * z) * dp * dp);
    }
    auto lagrange = [&](int j, long double t) {
      long double v = 1;
      for (int k = 0; k < kNodes; ++k)
        if (k != j) v *= (t - X[k]) / (X[j] - X[k]);
      return v;
    };
    for (int i = 0; i < kNodes; ++i) {
      x[i] = double(X[i]), w[i] = double(W[i]);
      for (int j = 0; j < kNodes; ++j) {
        long double sum = 0, half = (X[i] + 1) / 2;
        for (int k = 0; k < kNodes; ++k) sum += W[k] * lagrange(j, -1 + half * (X[k] + 1));
        S[i][j] = double(half * sum);
      }
    }
  }
};
const GaussCollocation& collocation() {
  static const GaussCollocation g;
  return g;
}

struct Piece {
  double C[3] = {0, 0, 0};
  double d = 0;  // optical depth
};
Piece compose(const Piece& front, const Piece& back) {
  Piece p;
  const double T = std::exp(-front.d);
  for (int q = 0; q < 3; ++q) p.C[q] = front.C[q] + T * back.C[q];
  p.d = front.d + back.d;
  return p;
}

// The scalar (and ds/dt) along one ray inside one cell, following the
// reference coordinates from the last point evaluated.
class RayField {
 public:
  RayField(const RefCell& c, const Ray& ray) : m_c(c), m_ray(ray), m_box(cellBox(c)), m_xi(referenceCentre(c.type)) {}
  double scalar(double t, double* dsdt = nullptr) {
    const Vec3 p = m_ray.origin + t * m_ray.dir;
    Vec3 xi;
    if (locate(m_c, p, xi, m_xi, m_box.size, 1e-9) != Located::Failed) m_xi = xi;
    const MapAt m = evaluateMap(m_c, m_xi, true);
    if (dsdt) {
      Vec3 w;
      *dsdt = solve3(m.col, m_ray.dir, w) ? dot(m.ds, w) : 0.0;
    }
    return m.s;
  }

 private:
  const RefCell& m_c;
  const Ray& m_ray;
  CellBox m_box;
  Vec3 m_xi;
};

Piece gaussPiece(RayField& f, const TransferFunction& tf, double a, double b) {
  const GaussCollocation& g = collocation();
  const double h = 0.5 * (b - a);
  double tau[kNodes];
  std::array<double, 3> col[kNodes];
  for (int i = 0; i < kNodes; ++i) {
    const double s = f.scalar(a + h * (g.x[i] + 1));
    tau[i] = tf.tau(s), col[i] = tf.color(s);
  }
  Piece p;
  for (int i = 0; i < kNodes; ++i) {
    double D = 0;
    for (int j = 0; j < kNodes; ++j) D += g.S[i][j] * tau[j];
    const double e = h * g.w[i] * tau[i] * std::exp(-h * D);
    for (int q = 0; q < 3; ++q) p.C[q] += e * col[i][q];
    p.d += h * g.w[i] * tau[i];
  }
  return p;
}

// Adaptive bisection: accept the two halves when they agree with the whole
// to `tol` in colour and in alpha (the halves are then far better than tol:
// the rule's error falls by ~2^9 per halving on smooth pieces).
Piece adaptivePiece(RayField& f, const TransferFunction& tf, double a, double b, const Piece& whole, double tol,
                    int depth) {
  const double m = 0.5 * (a + b);
  const Piece L = gaussPiece(f, tf, a, m), R = gaussPiece(f, tf, m, b), both = compose(L, R);
  double err = std::fabs(std::exp(-both.d) - std::exp(-whole.d));
  for (int q = 0; q < 3; ++q) err = std::max(err, std::fabs(both.C[q] - whole.C[q]));
  if (err <= tol) return both;
  if (depth >= 50 || !(m > a && b > m)) {
    ++g_depthLimited;
    return both;
  }
  return compose(adaptivePiece(f, tf, a, m, L, 0.5 * tol, depth + 1), adaptivePiece(f, tf, m, b, R, 0.5 * tol, depth + 1));
}

// The TF's control values, sorted and unique: where c or tau has a kink or a step.
std::vector<double> controlValues(const TransferFunction& tf) {
  std::vector<double> k;
  for (auto& c : tf.colors) k.push_back(c[0]);
  for (auto& o : tf.opacity) k.push_back(o[0]);
  std::sort(k.begin(), k.end());
  k.erase(std::unique(k.begin(), k.end()), k.end());
  return k;
}

// A root of f in [lo, hi] where f changes sign, to `tol` in t: Illinois
// steps, a bisection whenever they fail to halve the bracket.
template <class F>
double bracketedRoot(F f, double lo, double hi, double flo, double fhi, double tol) {
  int side = 0;
  double width = hi - lo;
  for (int it = 0; it < 200 && hi - lo > tol; ++it) {
    double m = (lo * fhi - hi * flo) / (fhi - flo);
    if (!(m > lo && m < hi) || hi - lo > 0.5 * width) m = 0.5 * (lo + hi);
    width = hi - lo;
    const double fm = f(m);
    if (fm == 0) return m;
    if ((fm < 0) == (flo < 0)) {
      lo = m, flo = fm;
      if (side == -1) fhi *= 0.5;
      side = -1;
    } else {
      hi = m, fhi = fm;
      if (side == 1) flo *= 0.5;
      side = 1;
    }
  }
  return 0.5 * (lo + hi);
}

constexpr double kIntervalTolerance = 1e-11;  // per interval, in colour and alpha
constexpr int kSamples = 16;                  // uniform samples per interval to find s's extrema and crossings

}  // namespace

// ---------------------------------------------------------------------------
int refCellNodeCount(int type) {
  switch (type) {
    case 10: return 4;
    case 11:
    case 12: return 8;
    case 13: return 6;
    case 14: return 5;
    default: throw std::invalid_argument("cell reference: unsupported VTK cell type " + std::to_string(type));
  }
}

Vec3 cellPoint(const RefCell& c, Vec3 xi) { return evaluateMap(c, xi, false).x; }
double cellScalar(const RefCell& c, Vec3 xi) { return evaluateMap(c, xi, true).s; }
bool inReferenceCell(int type, Vec3 xi, double tol) { return outsideBy(type, xi) <= tol; }

bool invertCellMap(const RefCell& c, Vec3 p, Vec3& xi, const Vec3* guess) {
  const CellBox box = cellBox(c);
  return locate(c, p, xi, guess ? *guess : referenceCentre(c.type), box.size, 1e-12) == Located::Inside;
}

std::vector<RayInterval> rayCellIntervals(const RefCell& c, const Ray& ray) {
  const FaceList& f = faces(c.type);
  std::vector<double> ts;
  for (int i = 0; i < f.ntris; ++i)
    triangleCrossing(c.x[size_t(f.tris[i][0])], c.x[size_t(f.tris[i][1])], c.x[size_t(f.tris[i][2])], ray, ts);
  for (int i = 0; i < f.nquads; ++i) {
    const Vec3 p[4] = {c.x[size_t(f.quads[i][0])], c.x[size_t(f.quads[i][1])], c.x[size_t(f.quads[i][2])],
                       c.x[size_t(f.quads[i][3])]};
    bilinearCrossings(p, ray, ts);
  }
  const CellBox box = cellBox(c);
  std::vector<double> cuts = {0.0};
  std::sort(ts.begin(), ts.end());
  for (double t : ts)
    if (t > cuts.back() + 1e-13 * box.size) cuts.push_back(t);  // equal crossings (edges, vertices) once
  std::vector<RayInterval> out;
  for (size_t k = 0; k + 1 < cuts.size(); ++k) classify(c, box, ray, cuts[k], cuts[k + 1], 0, out);
  return out;
}

void integrateCellInterval(const RefCell& c, const Ray& ray, double t0, double t1, const TransferFunction& tf,
                           double C[3], double& T) {
  if (!(t1 > t0)) return;
  RayField field(c, ray);
  // Samples, then the extrema of s between them (a root of ds/dt), so that
  // s is monotone between consecutive points of `pts`.
  struct Pt {
    double t, s;
  };
  std::vector<Pt> pts;
  double prevDs = 0;
  for (int k = 0; k <= kSamples; ++k) {
    const double t = k == kSamples ? t1 : t0 + (t1 - t0) * k / kSamples;
    double ds;
    const double s = field.scalar(t, &ds);
    if (k > 0 && ((prevDs < 0 && ds > 0) || (prevDs > 0 && ds < 0))) {
      auto slope = [&](double m) {
        double dm;
        field.scalar(m, &dm);
        return dm;
      };
      const double te = bracketedRoot(slope, pts.back().t, t, prevDs, ds, 1e-15 * (t1 - t0));
      pts.push_back({te, field.scalar(te)});
    }
    pts.push_back({t, s});
    prevDs = ds;
  }
  // Breakpoints where s crosses a control value (roots of s - s_k).
  const std::vector<double> K = controlValues(tf);
  std::vector<double> cuts = {t0, t1};
  for (size_t k = 0; k + 1 < pts.size(); ++k)
    for (double sk : K) {
      const double fa = pts[k].s - sk, fb = pts[k + 1].s - sk;
      if (fa == 0) cuts.push_back(pts[k].t);
      if (!(fa * fb < 0)) continue;
      cuts.push_back(bracketedRoot([&](double m) { return field.scalar(m) - sk; }, pts[k].t, pts[k + 1].t, fa, fb,
                                   1e-15 * (t1 - t0)));
    }
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
  Piece total;
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    if (!(b > a)) continue;
    const Piece whole = gaussPiece(field, tf, a, b);
    total = compose(total, adaptivePiece(field, tf, a, b, whole, kIntervalTolerance * (b - a) / (t1 - t0), 0));
  }
  for (int q = 0; q < 3; ++q) C[q] += T * total.C[q];
  T *= std::exp(-total.d);
}

namespace {

struct Hit {
  double t0, t1;
  uint32_t cell;
};

std::array<double, 4> compositeHits(std::vector<Hit>& hits, const std::vector<RefCell>& cells,
                                    const std::vector<double>* cellValues, const Ray& ray, const TransferFunction& tf) {
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) {
    return a.t0 < b.t0 || (a.t0 == b.t0 && (a.t1 < b.t1 || (a.t1 == b.t1 && a.cell < b.cell)));
  });
  double C[3] = {0, 0, 0}, T = 1, covered = -1e300;
  for (Hit h : hits) {
    // What an earlier interval covers is counted once: cells of a
    // conforming mesh overlap only where a ray lies in their shared face
    // (both count it inside), or by rounding where they abut.
    if (h.t0 < covered) {
      if (covered - h.t0 > 1e-9 * (1 + std::fabs(covered))) ++g_overlaps;
      h.t0 = covered;
    }
    if (!(h.t1 > h.t0)) continue;
    covered = h.t1;
    if (cellValues) {
      // Constant in the cell: c (1 - exp(-tau L)) exactly.
      const double v = (*cellValues)[h.cell], a = 1 - std::exp(-tf.tau(v) * (h.t1 - h.t0));
      const auto col = tf.color(v);
      for (int q = 0; q < 3; ++q) C[q] += T * col[size_t(q)] * a;
      T *= 1 - a;
    } else {
      integrateCellInterval(cells[h.cell], ray, h.t0, h.t1, tf, C, T);
    }
  }
  return {C[0], C[1], C[2], 1 - T};
}

Image renderCells(const std::vector<RefCell>& cells, const std::vector<double>* cellValues, const Camera& cam,
                  const TransferFunction& tf, int W, int H) {
  if (cellValues && cellValues->size() != cells.size())
    throw std::invalid_argument("cell reference: one cell value per cell expected");
  // Bin the cells by the screen box of their nodes (conservative: every
  // cell lies in its nodes' convex hull, the shape functions being >= 0).
  const Vec3 f = normalize(cam.focalPoint - cam.position), r = normalize(cross(f, cam.viewUp)), u = cross(r, f);
  const double tn = std::tan(cam.viewAngle * M_PI / 360.0), aspect = double(W) / H;
  std::vector<std::vector<uint32_t>> bins(size_t(W) * size_t(H));
  for (size_t ci = 0; ci < cells.size(); ++ci) {
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    bool all = false;
    for (const Vec3& p : cells[ci].x) {
      const Vec3 d = p - cam.position;
      const double x = dot(d, r), y = dot(d, u), z = dot(d, f);
      double px, py;
      if (cam.parallel) {
        px = (x / (cam.parallelScale * aspect) + 1) * W / 2 - 0.5;
        py = (1 - y / cam.parallelScale) * H / 2 - 0.5;
      } else {
        if (z <= 1e-9) {
          all = true;
          break;
        }
        px = (x / (z * tn * aspect) + 1) * W / 2 - 0.5;
        py = (1 - y / (z * tn)) * H / 2 - 0.5;
      }
      lo[0] = std::min(lo[0], px), hi[0] = std::max(hi[0], px);
      lo[1] = std::min(lo[1], py), hi[1] = std::max(hi[1], py);
    }
    int x0 = 0, x1 = W - 1, y0 = 0, y1 = H - 1;
    if (!all) {
      x0 = std::max(0, int(std::floor(lo[0])) - 1), x1 = std::min(W - 1, int(std::ceil(hi[0])) + 1);
      y0 = std::max(0, int(std::floor(lo[1])) - 1), y1 = std::min(H - 1, int(std::ceil(hi[1])) + 1);
    }
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) bins[size_t(y) * size_t(W) + size_t(x)].push_back(uint32_t(ci));
  }
  Image img(W, H);
  auto work = [&](int row0, int step) {
    std::vector<Hit> hits;
    for (int y = row0; y < H; y += step)
      for (int x = 0; x < W; ++x) {
        const Ray ray = pixelRay(cam, W, H, x, y);
        hits.clear();
        for (uint32_t ci : bins[size_t(y) * size_t(W) + size_t(x)])
          for (const RayInterval& iv : rayCellIntervals(cells[ci], ray)) hits.push_back({iv.t0, iv.t1, ci});
        const auto c = compositeHits(hits, cells, cellValues, ray, tf);
        float* p = img.pixel(x, y);
        for (int q = 0; q < 4; ++q) p[q] = float(c[size_t(q)]);
      }
  };
  std::thread other(work, 1, 2);
  work(0, 2);
  other.join();
  return img;
}

}  // namespace

std::array<double, 4> referenceRayCells(const std::vector<RefCell>& cells, const std::vector<double>* cellValues,
                                        const Ray& ray, const TransferFunction& tf) {
  std::vector<Hit> hits;
  for (size_t ci = 0; ci < cells.size(); ++ci)
    for (const RayInterval& iv : rayCellIntervals(cells[ci], ray)) hits.push_back({iv.t0, iv.t1, uint32_t(ci)});
  return compositeHits(hits, cells, cellValues, ray, tf);
}

Image referenceRenderCells(const std::vector<RefCell>& cells, const Camera& cam, const TransferFunction& tf, int W,
                           int H) {
  return renderCells(cells, nullptr, cam, tf, W, H);
}
Image referenceRenderCells(const std::vector<RefCell>& cells, const std::vector<double>& cellValues, const Camera& cam,
                           const TransferFunction& tf, int W, int H) {
  return renderCells(cells, &cellValues, cam, tf, W, H);
}

namespace {
// 0D, 1D and 2D cells (linear and quadratic): not volumes, skipped.
bool isLowerDimensional(int type) { return type < 10 || (type >= 21 && type <= 23); }
const DataArray& findArray(const std::vector<DataArray>& arrays, const std::string& name, const char* what) {
  for (auto& a : arrays)
    if (a.name == name) return a;
  throw std::invalid_argument(std::string("cell reference: no ") + what + " array '" + name + "'");
}
double tupleValue(const DataArray& a, size_t i) {
  if (a.components == 1) return a.values[i];
  double m = 0;
  for (int k = 0; k < a.components; ++k) m += a.values[i * size_t(a.components) + size_t(k)] * a.values[i * size_t(a.components) + size_t(k)];
  return std::sqrt(m);
}
}  // namespace

std::vector<RefCell> refCellsFromGrid(const UnstructuredGrid& g, const std::string& pointField) {
  const DataArray& a = findArray(g.pointData, pointField, "point");
  std::vector<RefCell> cells;
  for (size_t c = 0; c < g.cellCount(); ++c) {
    const int type = g.types[c];
    if (isLowerDimensional(type)) continue;
    RefCell rc;
    rc.type = type;
    const int n = refCellNodeCount(type);
    if (g.offsets[c + 1] - g.offsets[c] != n)
      throw std::invalid_argument("cell reference: cell " + std::to_string(c) + " has the wrong number of ids");
    for (int k = 0; k < n; ++k) {
      const size_t id = size_t(g.connectivity[size_t(g.offsets[c]) + size_t(k)]);
      rc.x.push_back(g.point(id));
      rc.s.push_back(tupleValue(a, id));
    }
    cells.push_back(std::move(rc));
  }
  return cells;
}

std::vector<double> cellValuesFromGrid(const UnstructuredGrid& g, const std::string& cellField) {
  const DataArray& a = findArray(g.cellData, cellField, "cell");
  std::vector<double> v;
  for (size_t c = 0; c < g.cellCount(); ++c)
    if (!isLowerDimensional(g.types[c])) v.push_back(tupleValue(a, c));
  return v;
}

CellReferenceStats cellReferenceStats() {
  return {g_inversions.load(), g_fallbacks.load(), g_missed.load(), g_depthLimited.load(), g_overlaps.load()};
}
void resetCellReferenceStats() { g_inversions = 0, g_fallbacks = 0, g_missed = 0, g_depthLimited = 0, g_overlaps = 0; }

}  // namespace tetvr::test
