// The exact emission-absorption integral over one segment on which extinction
// tau and colour c vary linearly (Moreland and Angel, 2004, evaluated exactly
// instead of through their 2D table).
//
// With optical depths a = tau_front * L and b = tau_back * L, transmittance
// along the segment is T(u) = exp(-(a u + (b - a) u^2 / 2)), u in [0, 1], and
//   C = c_front * (1 - psi) + c_back * (psi - zeta),  A = 1 - zeta,
//   zeta = exp(-(a + b) / 2),  psi = integral_0^1 T(u) du.
// attenuation() returns P = 1 - psi, Q = psi - zeta and A, each to ~1e-13.
#pragma once

namespace tetvr::transfer {

struct Attenuation {
  double P, Q, A;
};
Attenuation attenuation(double a, double b);

// Scaled complementary error function exp(x^2) erfc(x) and Dawson's integral
// exp(-x^2) * integral_0^x exp(t^2) dt, for x >= 0.
double erfcx(double x);
double dawson(double x);

}  // namespace tetvr::transfer
