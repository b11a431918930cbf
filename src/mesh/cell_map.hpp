// The map of a native cell from its reference cell, and its field, in one
// monomial form shared by every native type:
//   x(r) = a0 + a1 r0 + a2 r1 + a3 r2 + a4 r0 r1 + a5 r1 r2 + a6 r0 r2 + a7 r0 r1 r2.
// Hexahedra, voxels and pyramids are trilinear on the unit cube (a pyramid
// is the hexahedron whose four top nodes are its apex: VTK's pyramid shape
// functions); wedges are linear in the triangle (r0, r1 >= 0, r0 + r1 <= 1)
// times linear along r2 (VTK's wedge functions: a4 = a7 = 0). The slot
// convention is tetvr::nativeSlots (include/tetvr/mesh.hpp).
#pragma once
#include <cmath>
#include <cstdint>

namespace tetvr::mesh {

enum class CellShape : uint8_t { Trilinear, Prism };
inline CellShape shapeOf(int vtkType) { return vtkType == 13 ? CellShape::Prism : CellShape::Trilinear; }

// The reference coordinates of each of the eight slots.
inline constexpr double kTrilinearCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                                  {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
// A wedge's slots (0 1 2 2 3 4 5 5): its nodes at (0,0), (1,0), (0,1) in the triangle.
inline constexpr double kPrismCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 1, 0},
                                              {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {0, 1, 1}};
inline const double (*cornersOf(CellShape k))[3] { return k == CellShape::Prism ? kPrismCorner : kTrilinearCorner; }

// Monomial coefficients a[0..7] of `dim` components from the slots' values v[slot][c].
template <int dim>
inline void monomials(CellShape k, const double v[8][dim], double a[8][dim]) {
  for (int c = 0; c < dim; ++c) {
    if (k == CellShape::Trilinear) {
      a[0][c] = v[0][c];
      a[1][c] = v[1][c] - v[0][c];
      a[2][c] = v[3][c] - v[0][c];
      a[3][c] = v[4][c] - v[0][c];
      a[4][c] = (v[0][c] - v[1][c]) + (v[2][c] - v[3][c]);
      a[5][c] = (v[0][c] - v[3][c]) + (v[7][c] - v[4][c]);
      a[6][c] = (v[0][c] - v[1][c]) + (v[5][c] - v[4][c]);
      a[7][c] = ((v[1][c] - v[0][c]) + (v[3][c] - v[2][c])) + ((v[4][c] - v[5][c]) + (v[6][c] - v[7][c]));
    } else {  // wedge nodes 0 1 2 | 3 4 5 in slots 0 1 2 | 4 5 6
      a[0][c] = v[0][c];
      a[1][c] = v[1][c] - v[0][c];
      a[2][c] = v[2][c] - v[0][c];
      a[3][c] = v[4][c] - v[0][c];
      a[4][c] = 0;
      a[5][c] = (v[6][c] - v[4][c]) - (v[2][c] - v[0][c]);
      a[6][c] = (v[5][c] - v[4][c]) - (v[1][c] - v[0][c]);
      a[7][c] = 0;
    }
  }
}

// The value at r of one component.
inline double evalMonomial(const double* a, int stride, const double r[3]) {
  const double x = r[0], y = r[1], z = r[2];
  return a[0] + a[stride] * x + a[2 * stride] * y + a[3 * stride] * z + a[4 * stride] * (x * y) +
         a[5 * stride] * (y * z) + a[6 * stride] * (x * z) + a[7 * stride] * (x * y * z);
}

// x(r) and its Jacobian J[i][j] = d x_i / d r_j.
inline void evalMap(const double a[8][3], const double r[3], double x[3], double J[3][3]) {
  const double u = r[0], v = r[1], w = r[2];
  for (int i = 0; i < 3; ++i) {
    x[i] = a[0][i] + a[1][i] * u + a[2][i] * v + a[3][i] * w + a[4][i] * (u * v) + a[5][i] * (v * w) +
           a[6][i] * (u * w) + a[7][i] * (u * v * w);
    J[i][0] = a[1][i] + a[4][i] * v + a[6][i] * w + a[7][i] * (v * w);
    J[i][1] = a[2][i] + a[4][i] * u + a[5][i] * w + a[7][i] * (u * w);
    J[i][2] = a[3][i] + a[5][i] * v + a[6][i] * u + a[7][i] * (u * v);
  }
}

inline double det3(const double J[3][3]) {
  return J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) - J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
         J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
}

// x(r) alone.
inline void mapPoint(const double a[8][3], const double r[3], double x[3]) {
  const double u = r[0], v = r[1], w = r[2];
  for (int i = 0; i < 3; ++i)
    x[i] = a[0][i] + a[1][i] * u + a[2][i] * v + a[3][i] * w + a[4][i] * (u * v) + a[5][i] * (v * w) +
           a[6][i] * (u * w) + a[7][i] * (u * v * w);
}

// Solves J x = b through the adjugate (one determinant, not Cramer's four).
// False where J is singular.
inline bool solve3(const double J[3][3], const double b[3], double x[3]) {
  const double c0 = J[1][1] * J[2][2] - J[1][2] * J[2][1], c1 = J[1][2] * J[2][0] - J[1][0] * J[2][2],
               c2 = J[1][0] * J[2][1] - J[1][1] * J[2][0];
  const double d = J[0][0] * c0 + J[0][1] * c1 + J[0][2] * c2;
  if (!(std::fabs(d) > 0)) return false;
  const double inv = 1.0 / d;
  x[0] = (c0 * b[0] + (J[0][2] * J[2][1] - J[0][1] * J[2][2]) * b[1] + (J[0][1] * J[1][2] - J[0][2] * J[1][1]) * b[2]) * inv;
  x[1] = (c1 * b[0] + (J[0][0] * J[2][2] - J[0][2] * J[2][0]) * b[1] + (J[0][2] * J[1][0] - J[0][0] * J[1][2]) * b[2]) * inv;
  x[2] = (c2 * b[0] + (J[0][1] * J[2][0] - J[0][0] * J[2][1]) * b[1] + (J[0][0] * J[1][1] - J[0][1] * J[1][0]) * b[2]) * inv;
  return true;
}

// Whether r lies in the reference cell, within `tol`.
inline bool insideReference(CellShape k, const double r[3], double tol) {
  if (r[2] < -tol || r[2] > 1 + tol || r[0] < -tol || r[1] < -tol) return false;
  return k == CellShape::Prism ? r[0] + r[1] <= 1 + tol : r[0] <= 1 + tol && r[1] <= 1 + tol;
}

// Newton's method for x(r) = p from the guess in r. True when it converged:
// a step below `tol` in reference units (the point is then within about
// tol^2 times the map's curvature), within 30 iterations. `kappa`, where
// known: a bound on Newton's contraction, the error after a step of size h
// being at most kappa h^2; a step with kappa h^2 below tol^2 converged too
// (one iteration fewer).
inline bool invertMap(const double a[8][3], const double p[3], double r[3], double tol = 1e-12, double kappa = 0) {
  for (int it = 0; it < 30; ++it) {
    double x[3], J[3][3];
    evalMap(a, r, x, J);
    const double f[3] = {p[0] - x[0], p[1] - x[1], p[2] - x[2]};
    double dr[3];
    if (!solve3(J, f, dr)) return false;
    double step = 0;
    for (int j = 0; j < 3; ++j) {
      // Damped: the reference cell has unit size, a larger step overshoots.
      const double s = dr[j] < -0.5 ? -0.5 : dr[j] > 0.5 ? 0.5 : dr[j];
      r[j] += s;
      const double size = std::fabs(dr[j]);
      step = size > step ? size : step;
    }
    if (step < tol || (kappa > 0 && kappa * step * step < tol * tol && step < 0.5)) return true;
  }
  return false;
}

}  // namespace tetvr::mesh
