// The emission-absorption integral along a ray segment through a native
// cell, whose scalar s(t) = f(x^-1(p(t))) is not linear in t.
//
// 1. The scalar along the segment as polynomials. At u = 0, 1/4, 1/2, 3/4, 1
//    of the segment, the reference coordinates (linear in u when the cell's
//    map is affine; else Newton's method on the map from the linear guess)
//    give the field; the quartic through those five values is exact for a
//    parallelepiped (the trilinear field along a line is a cubic), and for a
//    curved cell its last coefficient estimates its error: above the
//    tolerance, the segment is halved (up to 16 pieces).
// 2. Where the scalar's polynomial crosses a control point of the transfer
//    function (bracketed on 16 sub-intervals, with the polynomial's second
//    derivative bounding what lies between samples; then bisection), the
//    piece is cut, so that colour and extinction are linear in s on each cut.
// 3. A cut whose polynomial is linear within the tolerance takes the closed
//    form of the tetrahedra (PreIntegrator::integrate). Any other: the
//    optical depth is the exact integral of a polynomial, and the colour
//    integral c tau exp(-depth) is Gauss-Legendre (5 nodes), halved where it
//    differs from its two halves by more than the tolerance.
// The cuts composite front to back. The tolerance on s is set so that its
// effect on colour and opacity is below 1e-7 (docs/rendering_model.md).
#include <algorithm>
#include <cmath>

#include "mesh/cell_map.hpp"
#include "render/native_cell.hpp"
#include "transfer/attenuation.hpp"

namespace tetvr::render {
namespace {

using transfer::PreIntegrator;

constexpr double kColourTolerance = 1e-7;
// Up to this many chords, a cut takes the closed form on each (cheaper than
// the Gauss-Legendre rules and their exponentials: a thin chord is a short
// polynomial).
constexpr int kMaxChords = 4;

// A polynomial c0 + c1 w + ... + c4 w^4 on w in [0, 1].
struct Poly {
  double c[5];
  double operator()(double w) const { return c[0] + w * (c[1] + w * (c[2] + w * (c[3] + w * c[4]))); }
  // The integral from 0 to w.
  double integral(double w) const {
    return w * (c[0] + w * (c[1] / 2 + w * (c[2] / 3 + w * (c[3] / 4 + w * (c[4] / 5)))));
  }
  double slope(double w) const { return c[1] + w * (2 * c[2] + w * (3 * c[3] + w * (4 * c[4]))); }
  // An enclosure of p over [0, 1]: the least and greatest of its Bernstein
  // coefficients.
  void range(double& lo, double& hi) const {
    const double b[5] = {c[0], c[0] + c[1] / 4, c[0] + c[1] / 2 + c[2] / 6, c[0] + 0.75 * c[1] + c[2] / 2 + c[3] / 4,
                         c[0] + c[1] + c[2] + c[3] + c[4]};
    lo = hi = b[0];
    for (int k = 1; k < 5; ++k) lo = std::min(lo, b[k]), hi = std::max(hi, b[k]);
  }
  // A bound on |p''| over [0, 1].
  double curvature() const { return 2 * std::fabs(c[2]) + 6 * std::fabs(c[3]) + 12 * std::fabs(c[4]); }
  // A bound on how far p strays from its chord over [0, 1]: the maxima of
  // |w^2 - w|, |w^3 - w| and |w^4 - w| there are 1/4, 2/(3 sqrt 3) and
  // 3/4^(4/3) (0.3849, 0.4725).
  double chordDeviation() const { return 0.25 * std::fabs(c[2]) + 0.385 * std::fabs(c[3]) + 0.4725 * std::fabs(c[4]); }
};

// The quartic through v at w = 0, 1/4, 1/2, 3/4, 1.
Poly quartic(const double v[5]) {
  // Newton's divided differences on the equidistant nodes, h = 1/4.
  const double d1[4] = {v[1] - v[0], v[2] - v[1], v[3] - v[2], v[4] - v[3]};
  const double d2[3] = {d1[1] - d1[0], d1[2] - d1[1], d1[3] - d1[2]};
  const double d3[2] = {d2[1] - d2[0], d2[2] - d2[1]};
  const double d4 = d3[1] - d3[0];
  // p(w) = v0 + a1 s + a2 s(s-1) + a3 s(s-1)(s-2) + a4 s(s-1)(s-2)(s-3), s = 4 w.
  const double a1 = d1[0], a2 = d2[0] / 2, a3 = d3[0] / 6, a4 = d4 / 24;
  // In powers of s, then of w = s / 4.
  const double s1 = a1 - a2 + 2 * a3 - 6 * a4, s2 = a2 - 3 * a3 + 11 * a4, s3 = a3 - 6 * a4, s4 = a4;
  return Poly{{v[0], s1 * 4, s2 * 16, s3 * 64, s4 * 256}};
}

struct Piece {
  double u0, u1;
  Poly p;
};
constexpr int kMaxPieces = 16;
struct Pieces {
  Piece p[kMaxPieces];
  int n = 0;
};

struct Ray {
  double A, B;
  bool parallel;
  double dIn, dOut;
  void point(double u, double p[3]) const {
    const double d = dIn + u * (dOut - dIn);
    p[0] = parallel ? A : A * d;
    p[1] = parallel ? B : B * d;
    p[2] = d;
  }
};

double fieldAt(const NativeField& c, const double r[3]) { return mesh::evalMonomial(c.field, 1, r); }

// Step 1 on [u0, u1], whose ends have reference coordinates r0, r1.
// The derivative of the reference coordinates along the segment at r:
// J(r)^-1 dp/du (false where J is singular).
bool tangent(const NativeField& cell, const double r[3], const double dp[3], double t[3]) {
  double x[3], J[3][3];
  mesh::evalMap(cell.map, r, x, J);
  return mesh::solve3(J, dp, t);
}

// How far the field at r is from the field at x^-1(p), to first order: the
// field's gradient along Newton's correction J(r)^-1 (p - x(r)). (Infinite
// where J is singular.)
double fieldError(const NativeField& cell, const double r[3], const double p[3]) {
  double x[3], J[3][3], e[3];
  mesh::evalMap(cell.map, r, x, J);
  const double f[3] = {p[0] - x[0], p[1] - x[1], p[2] - x[2]};
  if (!mesh::solve3(J, f, e)) return 1e300;
  const double* a = cell.field;
  const double g0 = a[1] + a[4] * r[1] + a[6] * r[2] + a[7] * (r[1] * r[2]);
  const double g1 = a[2] + a[4] * r[0] + a[5] * r[2] + a[7] * (r[0] * r[2]);
  const double g2 = a[3] + a[5] * r[1] + a[6] * r[0] + a[7] * (r[0] * r[1]);
  return std::fabs(g0 * e[0] + g1 * e[1] + g2 * e[2]);
}

void model(const NativeField& cell, const Ray& ray, double u0, double u1, const double r0[3], const double r1[3],
           double tolS, int depth, Pieces& out) {
  double r[5][3], v[5];
  for (int a = 0; a < 3; ++a) r[0][a] = r0[a], r[4][a] = r1[a];
  // Curved cells: the guesses from the cubic (Hermite) through the ends
  // and their tangents, then Newton's method; unless the reference
  // coordinates stay linear within what the field's tolerance allows.
  double extent = 0;
  for (int a = 0; a < 3; ++a) extent = std::max(extent, std::fabs(r1[a] - r0[a]));
  bool linear = cell.affine || cell.bend * extent * extent * cell.gradient <= 0.25 * tolS;
  if (!linear) {
    // The bound failed; the field's error at the linear midpoint (where a
    // smooth bend of the reference coordinates strays most) may still show
    // them linear enough.
    double p[3], rm[3];
    ray.point(0.5 * (u0 + u1), p);
    for (int a = 0; a < 3; ++a) rm[a] = 0.5 * (r0[a] + r1[a]);
    linear = fieldError(cell, rm, p) <= 0.25 * tolS;
  }
  const double tolR = std::min(1e-4, std::max(1e-12, std::sqrt(0.1 * tolS / std::max(cell.gradient, 1e-300))));
  double t0[3] = {0, 0, 0}, t1[3] = {0, 0, 0};
  bool hermite = false;
  if (!linear) {
    double p0[3], p1[3], dp[3];
    ray.point(u0, p0);
    ray.point(u1, p1);
    for (int a = 0; a < 3; ++a) dp[a] = p1[a] - p0[a];
    hermite = tangent(cell, r0, dp, t0) && tangent(cell, r1, dp, t1);
  }
  for (int k = 1; k < 4; ++k) {
    const double w = k / 4.0;
    for (int a = 0; a < 3; ++a) r[k][a] = r0[a] + w * (r1[a] - r0[a]);
    if (hermite) {
      const double w2 = w * w, w3 = w2 * w;
      const double h00 = 2 * w3 - 3 * w2 + 1, h10 = w3 - 2 * w2 + w, h01 = -2 * w3 + 3 * w2, h11 = w3 - w2;
      for (int a = 0; a < 3; ++a) r[k][a] = h00 * r0[a] + h10 * t0[a] + h01 * r1[a] + h11 * t1[a];
    }
  }
  if (!linear) {
    // The cubic's error, the field's error at its midpoint (fieldError):
    // within the tolerance, the cubic's points stand; else Newton's method
    // from them.
    double p[3];
    ray.point(0.5 * (u0 + u1), p);
    if (!hermite || fieldError(cell, r[2], p) > 0.25 * tolS) {
      for (int k = 1; k < 4; ++k) {
        ray.point(u0 + (k / 4.0) * (u1 - u0), p);
        double guess[3] = {r[k][0], r[k][1], r[k][2]};
        // (As accurate as the field's tolerance needs: a step below tolR
        // leaves an error of order tolR^2.)
        // (Newton's error after a step h is at most |J^-1| max|x''| h^2 / 2,
        // below 12 bend h^2.)
        if (!mesh::invertMap(cell.map, p, r[k], tolR, 12 * cell.bend)) std::copy(guess, guess + 3, r[k]);
      }
    }
  }
  for (int k = 0; k < 5; ++k) v[k] = fieldAt(cell, r[k]);
  const Poly p = quartic(v);
  if (!linear && depth < 4 && 0.25 * std::fabs(p.c[4]) > tolS) {
    model(cell, ray, u0, 0.5 * (u0 + u1), r[0], r[2], tolS, depth + 1, out);
    model(cell, ray, 0.5 * (u0 + u1), u1, r[2], r[4], tolS, depth + 1, out);
    return;
  }
  out.p[out.n++] = {u0, u1, p};
}

// The roots of p(w) = b in [0, 1] (step 2), appended in increasing order.
void crossings(const Poly& p, double b, double* roots, int& n, int cap) {
  constexpr int kN = 16;
  const double margin = p.curvature() / (8.0 * kN * kN);
  double w0 = 0, f0 = p(0) - b;
  auto bisect = [&](double lo, double hi, double flo) {
    for (int i = 0; i < 60 && hi - lo > 1e-15; ++i) {
      const double mid = 0.5 * (lo + hi), fm = p(mid) - b;
      if ((fm > 0) == (flo > 0)) lo = mid, flo = fm;
      else hi = mid;
    }
    return 0.5 * (lo + hi);
  };
  for (int i = 1; i <= kN; ++i) {
    const double w1 = double(i) / kN, f1 = p(w1) - b;
    if ((f0 > 0) != (f1 > 0)) {
      if (n < cap) roots[n++] = bisect(w0, w1, f0);
    } else if (std::fabs(f0) <= margin || std::fabs(f1) <= margin) {
      // No sign change, but an extremum between the samples may reach b.
      const double g0 = p.slope(w0), g1 = p.slope(w1);
      if ((g0 > 0) != (g1 > 0)) {
        double lo = w0, hi = w1, glo = g0;
        for (int k = 0; k < 60 && hi - lo > 1e-15; ++k) {
          const double mid = 0.5 * (lo + hi), gm = p.slope(mid);
          if ((gm > 0) == (glo > 0)) lo = mid, glo = gm;
          else hi = mid;
        }
        const double we = 0.5 * (lo + hi), fe = p(we) - b;
        if ((fe > 0) != (f0 > 0) && n + 1 < cap) {
          roots[n++] = bisect(w0, we, f0);
          roots[n++] = bisect(we, w1, fe);
        }
      }
    }
    w0 = w1, f0 = f1;
  }
}

// Gauss-Legendre on [0, 1], two, three and five nodes.
constexpr double kNode2[2] = {0.211324865405187, 0.788675134594813};
constexpr double kNode3[3] = {0.112701665379258, 0.5, 0.887298334620742};
constexpr double kWeight3[3] = {0.277777777777778, 0.444444444444444, 0.277777777777778};
constexpr double kNode[5] = {0.046910077030668, 0.230765344947158, 0.5, 0.769234655052842, 0.953089922969332};
constexpr double kWeight[5] = {0.118463442528095, 0.239314335249683, 0.284444444444444, 0.239314335249683,
                               0.118463442528095};

struct Cut {
  const Poly* p;
  const PreIntegrator::Interval* iv;
  double wa, wb, len;  // the cut [wa, wb] of the piece, world length per unit of w
  double tau(double w) const { return iv->t + iv->dt * ((*p)(w) - iv->s0); }
  // Optical depth from wa to w.
  double depth(double w) const {
    return len * (iv->t * (w - wa) + iv->dt * ((p->integral(w) - p->integral(wa)) - iv->s0 * (w - wa)));
  }
  void add(double w, double weight, double C[3]) const {
    const double ds = (*p)(w) - iv->s0, g = weight * len * tau(w) * std::exp(-depth(w));
    for (int c = 0; c < 3; ++c) C[c] += g * (iv->c[c] + iv->dc[c] * ds);
  }
  // The colour integral over [a, b] by five-node Gauss-Legendre, where it
  // differs from the three-node rule by at most tol (an estimate of the
  // three-node rule's error, far above the five-node rule's); else halved.
  void adapt(double a, double b, double tol, int level, double C[3]) const {
    // Three nodes where they differ from two by at most tol / 10 (the
    // difference estimates the two-node rule's error, far above the
    // three-node rule's); else five against three.
    double g3[3] = {0, 0, 0}, g2[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) add(a + (b - a) * kNode3[k], kWeight3[k] * (b - a), g3);
    for (int k = 0; k < 2; ++k) add(a + (b - a) * kNode2[k], 0.5 * (b - a), g2);
    double err3 = 0;
    for (int c = 0; c < 3; ++c) err3 = std::max(err3, std::fabs(g3[c] - g2[c]));
    if (err3 <= 0.1 * tol) {
      for (int c = 0; c < 3; ++c) C[c] = g3[c];
      return;
    }
    double g5[3] = {0, 0, 0};
    for (int k = 0; k < 5; ++k) add(a + (b - a) * kNode[k], kWeight[k] * (b - a), g5);
    double err = 0;
    for (int c = 0; c < 3; ++c) err = std::max(err, std::fabs(g5[c] - g3[c]));
    if (err <= tol || level >= 12) {
      for (int c = 0; c < 3; ++c) C[c] = g5[c];
      return;
    }
    const double m = 0.5 * (a + b);
    double cl[3], cr[3];
    adapt(a, m, tol / 2, level + 1, cl);
    adapt(m, b, tol / 2, level + 1, cr);
    for (int c = 0; c < 3; ++c) C[c] = cl[c] + cr[c];
  }
};

// The tolerance on s for a segment of length L in a TF interval of this
// intervalSlope(): as integrateNative's tolS from the interval's own slopes
// (none: 0).
double slopeTolerance(double slope, double L) {
  if (slope < 0) return 0;
  const double K = L * slope;
  return K > 0 ? kColourTolerance / K : 1e300;
}

// Composites premultiplied (C, 1 - T) of a cut behind what is already there.
void composite(double C[3], double& T, const double c[3], double alpha) {
  for (int k = 0; k < 3; ++k) C[k] += T * c[k];
  T *= 1 - alpha;
}

void integratePiece(const PreIntegrator& pre, const Piece& pc, double L, double tolS, int interval, double C[3],
                    double& T) {
  const Poly& p = pc.p;
  const double len = L * (pc.u1 - pc.u0);
  if (p.chordDeviation() <= tolS) {  // linear within the tolerance: the closed form
    float out[4];
    pre.integrate(p(0), p(1), len, out);
    const double c[3] = {out[0], out[1], out[2]};
    composite(C, T, c, out[3]);
    return;
  }
  double cuts[66];
  cuts[0] = 0.0;
  int ncuts = 1;
  if (interval < 0) {
    // The control points within the polynomial's range: its Bernstein
    // coefficients on [0, 1] enclose it.
    double lo, hi;
    p.range(lo, hi);
    const double margin = 1e-12 * (std::fabs(lo) + std::fabs(hi));
    const auto& b = pre.breaks();
    for (auto it = std::lower_bound(b.begin(), b.end(), lo - margin); it != b.end() && *it <= hi + margin; ++it)
      crossings(p, *it, cuts, ncuts, 64);
  }
  cuts[ncuts++] = 1.0;
  std::sort(cuts, cuts + ncuts);
  const double curvature = p.curvature();
  for (int i = 0; i + 1 < ncuts; ++i) {
    const double wa = cuts[i], wb = cuts[i + 1];
    if (!(wb > wa)) continue;
    const int k = interval >= 0 ? interval : pre.intervalIndex(p(0.5 * (wa + wb)));
    const PreIntegrator::Interval& iv = pre.interval(k);
    if (iv.dt == 0 && iv.dc[0] == 0 && iv.dc[1] == 0 && iv.dc[2] == 0) {  // constant colour and extinction
      const double alpha = -std::expm1(-len * (wb - wa) * iv.t);
      const double c[3] = {iv.c[0] * alpha, iv.c[1] * alpha, iv.c[2] * alpha};
      composite(C, T, c, alpha);
      continue;
    }
    // Where a few chords follow the polynomial within the tolerance (a chord
    // over a stretch h strays from it by at most h^2 max|p''| / 8): the
    // closed form on each, in double. The tolerance on s here comes from
    // this interval's own slopes (the cut's share of the segment's 1e-7 by
    // length, as tolS from the whole TF's), at least tolS.
    const double tolCut = interval >= 0 ? tolS : std::max(tolS, slopeTolerance(intervalSlope(pre, k), L));
    const double chords = (wb - wa) * std::sqrt(curvature / (8 * tolCut));
    if (chords <= kMaxChords) {
      const int m = std::max(1, int(std::ceil(chords)));
      const double h = (wb - wa) / m;
      double sa = p(wa);
      for (int j = 1; j <= m; ++j) {
        const double sb = j == m ? p(wb) : p(wa + j * h);
        const double dF = sa - iv.s0, dB = sb - iv.s0;
        const transfer::Attenuation at =
            transfer::attenuation((iv.t + iv.dt * dF) * (len * h), (iv.t + iv.dt * dB) * (len * h));
        const double w0 = at.P + at.Q, w1 = dF * at.P + dB * at.Q;
        const double c[3] = {iv.c[0] * w0 + iv.dc[0] * w1, iv.c[1] * w0 + iv.dc[1] * w1, iv.c[2] * w0 + iv.dc[2] * w1};
        composite(C, T, c, at.A);
        sa = sb;
      }
      continue;
    }
    const Cut cut{&p, &iv, wa, wb, len};
    const double alpha = -std::expm1(-cut.depth(wb));
    double c[3];
    cut.adapt(wa, wb, kColourTolerance, 0, c);
    composite(C, T, c, alpha);
  }
}

}  // namespace

double intervalSlope(const PreIntegrator& pre, int k) {
  const auto& b = pre.breaks();
  if (k <= 0 || k >= int(b.size())) return 0;
  const PreIntegrator::Interval& iv = pre.interval(k);
  const double w = b[size_t(k)] - b[size_t(k - 1)];
  auto larger = [](double p, double q) { return p > q ? p : q; };
  const double tau = larger(std::fabs(iv.t), std::fabs(iv.t + iv.dt * w)), dt = std::fabs(iv.dt);
  double c = 0, dc = 0;
  for (int j = 0; j < 3; ++j) {
    c = larger(c, larger(std::fabs(iv.c[j]), std::fabs(iv.c[j] + iv.dc[j] * w)));
    dc = larger(dc, std::fabs(iv.dc[j]));
  }
  return larger(dt, dc * tau + c * dt);
}

void integrateNative(const PreIntegrator& pre, const NativeField& cell, const NativeSegment& s, double A, double B,
                     bool parallel, double rayLength, float rgba[4]) {
  double L = (s.dOut - s.dIn) * rayLength;
  if (!(L > 0)) L = 0;
  if (cell.constant) {
    const double v = cell.field[0];
    pre.integrate(v, v, L, rgba);
    return;
  }
  // The tolerance on s: its effect on opacity (L max|dtau/ds| ds) and on
  // colour (L (max|dc/ds| max tau + max c max|dtau/ds|) ds) below 1e-7.
  const auto& x = pre.extremes();
  const double K = L * std::max(x.dtau, x.dc * x.tau + x.c * x.dtau);
  double tolS = K > 0 ? kColourTolerance / K : 1e300;
  // A cell within one TF interval: that interval's slopes bound the effect.
  if (cell.interval >= 0) tolS = std::max(tolS, slopeTolerance(cell.slope, L));
  const Ray ray{A, B, parallel, s.dIn, s.dOut};
  Pieces pieces;
  model(cell, ray, 0.0, 1.0, s.rIn, s.rOut, tolS, 0, pieces);
  double C[3] = {0, 0, 0}, T = 1;
  for (int i = 0; i < pieces.n; ++i) integratePiece(pre, pieces.p[i], L, tolS, cell.interval, C, T);
  rgba[0] = float(C[0]);
  rgba[1] = float(C[1]);
  rgba[2] = float(C[2]);
  rgba[3] = float(1 - T);
}

}  // namespace tetvr::render
