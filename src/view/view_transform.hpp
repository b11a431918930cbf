// The per-frame view transform: world -> eye coordinates (x right, y up, d the
// depth along the view direction) -> screen coordinates (u, v) in pixels, with
// pixel centres at integers. Every node is projected once per frame, and its
// screen position is snapped to 1/65536 pixel (kFixedShift bits) so that the
// edge functions of the scan converter are exact integers.
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

#include "tetvr/camera.hpp"
#include "tetvr/types.hpp"

namespace tetvr::view {

constexpr int kFixedShift = 16;
constexpr double kFixedOne = double(int64_t(1) << kFixedShift);

struct EyePoint {
  double x, y, d;
};

// A projected node: fixed-point screen position and the values that are
// linear across a face in screen space: h = d and hs = s (orthographic), or
// h = 1/d and hs = s/d (perspective).
struct ProjectedNode {
  int64_t X, Y;
  double h, hs;
};

class ViewTransform {
 public:
  ViewTransform(const Camera& camera, int width, int height, const Bounds& sceneBounds);

  int width() const { return m_w; }
  int height() const { return m_h; }
  bool parallel() const { return m_parallel; }
  // Rays start at this depth: 0 (the camera plane) for orthographic views, a
  // tiny positive distance for perspective views (cells in front of it are
  // clipped exactly there).
  double nearDepth() const { return m_near; }
  const Vec3& eye() const { return m_eye; }
  const Vec3& forward() const { return m_forward; }

  EyePoint toEye(double x, double y, double z) const {
    double px = x - m_eye.x, py = y - m_eye.y, pz = z - m_eye.z;
    return {m_right.x * px + m_right.y * py + m_right.z * pz, m_up.x * px + m_up.y * py + m_up.z * pz,
            m_forward.x * px + m_forward.y * py + m_forward.z * pz};
  }
  // Screen position of an eye point in front of the near plane.
  void toScreen(const EyePoint& e, double& u, double& v) const {
    if (m_parallel) {
      u = e.x * m_k + m_cu;
      v = -e.y * m_k + m_cv;
    } else {
      u = e.x / e.d * m_k + m_cu;
      v = -e.y / e.d * m_k + m_cv;
    }
  }
  static int64_t toFixed(double u);
  // Pixel centre (i, j) in the eye plane at unit depth (perspective) or on the
  // camera plane (orthographic): the ray's direction per unit depth, or origin.
  double rayA(double i) const { return (i - m_cu) * m_invK; }
  double centreU() const { return m_cu; }
  double invScale() const { return m_invK; }
  double rayB(double j) const { return (m_cv - j) * m_invK; }
  // World length of the ray per unit of depth at pixel (i, j).
  double rayLengthPerDepth(int i, int j) const {
    if (m_parallel) return 1.0;
    double a = rayA(i), b = rayB(j);
    return std::sqrt(1.0 + a * a + b * b);
  }

  void project(const std::vector<Node>& nodes, std::vector<ProjectedNode>& out, std::vector<uint8_t>& behind) const;
  // Nodes [begin, end) only, into out[begin, end) and behind[begin, end).
  void project(const Node* nodes, size_t begin, size_t end, ProjectedNode* out, uint8_t* behind) const;
  // Conservative test: can anything inside `b` be visible?
  bool mayBeVisible(const Bounds& b) const;

 private:
  Vec3 m_eye, m_right, m_up, m_forward;
  bool m_parallel;
  int m_w, m_h;
  double m_k, m_invK, m_cu, m_cv, m_near, m_halfH, m_halfW;
};

}  // namespace tetvr::view
