// Transfer function: piecewise-linear colour c(s) and opacity a(s) in data
// units, clamped outside their control points. Extinction per unit length is
// tau(s) = a(s) / unit_distance (VTK's convention for unstructured grids).
#pragma once
#include <array>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace tetvr {

struct TransferFunction {
  std::vector<std::array<double, 4>> colors;   // s, r, g, b (sorted by s)
  std::vector<std::array<double, 2>> opacity;  // s, a       (sorted by s)
  double unitDistance = 1.0;
  std::array<double, 3> background{0.32, 0.34, 0.43};

  std::array<double, 3> color(double s) const;
  double alpha(double s) const;
  double tau(double s) const { return alpha(s) / unitDistance; }
  // The limits at s from below (below = true) or from above: at a step (two
  // control points at the same s) each side takes its own value.
  std::array<double, 3> colorLimit(double s, bool below) const;
  double alphaLimit(double s, bool below) const;
  double tauLimit(double s, bool below) const { return alphaLimit(s, below) / unitDistance; }
  // The range spanned by the control points.
  double rangeMin() const;
  double rangeMax() const;
  // Maps the TF's own range linearly onto [lo, hi] (--tf-rescale).
  void rescale(double lo, double hi);
  nlohmann::json toJson() const;
};

// Parses tetvr's JSON ({"colors", "opacity", "unit_distance", "background"}) or a
// ParaView colormap preset (an object or a list with "RGBPoints" and "Points").
// `source` names the file in error messages.
TransferFunction parseTransferFunction(const std::string& text, const std::string& source);
TransferFunction loadTransferFunction(const std::string& path);

// The default: a perceptual colour map (viridis) and an opacity ramp over the
// field's range, with a unit distance relative to the mesh size.
TransferFunction defaultTransferFunction(double scalarMin, double scalarMax, double meshDiagonal);

}  // namespace tetvr
