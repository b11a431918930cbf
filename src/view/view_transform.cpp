#include "view/view_transform.hpp"

#include <algorithm>
#include <cmath>

namespace tetvr::view {

ViewTransform::ViewTransform(const Camera& c, int width, int height, const Bounds& scene)
    : m_eye(c.position), m_parallel(c.parallel), m_w(width), m_h(height) {
  m_forward = normalize(c.focalPoint - c.position);
  m_right = normalize(cross(m_forward, c.viewUp));
  m_up = cross(m_right, m_forward);
  double aspect = double(width) / double(height);
  if (m_parallel) {
    m_k = height / (2.0 * c.parallelScale);
    m_halfH = c.parallelScale;
  } else {
    double t = std::tan(c.viewAngle * M_PI / 360.0);
    m_k = height / (2.0 * t);
    m_halfH = t;
  }
  m_halfW = m_halfH * aspect;
  m_invK = 1.0 / m_k;
  m_cu = width / 2.0 - 0.5;
  m_cv = height / 2.0 - 0.5;
  m_near = 0.0;
  if (!m_parallel) {
    double far = 0;
    for (int i = 0; i < 8; ++i) {
      Vec3 p((i & 1) ? scene.hi.x : scene.lo.x, (i & 2) ? scene.hi.y : scene.lo.y, (i & 4) ? scene.hi.z : scene.lo.z);
      far = std::max(far, length(p - m_eye));
    }
    m_near = 1e-6 * std::max(far, 1e-300);
  }
}

int64_t ViewTransform::toFixed(double u) {
  constexpr double lim = 70368744177664.0;  // 2^46 pixels
  if (!(u == u)) return 0;  // (NaN: rejected on input; no undefined conversion here)
  u = std::clamp(u, -lim, lim);
  // std::llround (halves away from zero) without the library call: the
  // truncation is exact below 2^63 and so is the fraction v - trunc(v).
  const double v = u * kFixedOne;
  const int64_t i = int64_t(v);
  const double frac = v - double(i);
  return i + (frac >= 0.5) - (frac <= -0.5);
}

void ViewTransform::project(const std::vector<Node>& nodes, std::vector<ProjectedNode>& out,
                            std::vector<uint8_t>& behind) const {
  out.resize(nodes.size());
  behind.resize(nodes.size());
  project(nodes.data(), 0, nodes.size(), out.data(), behind.data());
}

void ViewTransform::project(const Node* nodes, size_t begin, size_t end, ProjectedNode* out, uint8_t* behind) const {
  for (size_t i = begin; i < end; ++i) {
    const Node& n = nodes[i];
    EyePoint e = toEye(n.x, n.y, n.z);
    if (e.d < m_near) {
      behind[i] = 1;
      out[i] = {0, 0, 0, 0};
      continue;
    }
    behind[i] = 0;
    double u, v;
    toScreen(e, u, v);
    if (m_parallel) out[i] = {toFixed(u), toFixed(v), e.d, double(n.s)};
    else out[i] = {toFixed(u), toFixed(v), 1.0 / e.d, double(n.s) / e.d};
  }
}

bool ViewTransform::mayBeVisible(const Bounds& b) const {
  if (b.empty()) return false;
  // Count corners outside each frustum plane; all outside one plane: invisible.
  int out[5] = {0, 0, 0, 0, 0};
  const double slack = 1.0 + 4.0 / std::min(m_w, m_h);  // a pixel or so of margin
  for (int i = 0; i < 8; ++i) {
    EyePoint e = toEye((i & 1) ? b.hi.x : b.lo.x, (i & 2) ? b.hi.y : b.lo.y, (i & 4) ? b.hi.z : b.lo.z);
    double w = m_parallel ? 1.0 : e.d;
    out[0] += e.d < m_near;
    out[1] += e.x > m_halfW * slack * w;
    out[2] += e.x < -m_halfW * slack * w;
    out[3] += e.y > m_halfH * slack * w;
    out[4] += e.y < -m_halfH * slack * w;
  }
  for (int k = 0; k < 5; ++k)
    if (out[k] == 8) return false;
  return true;
}

}  // namespace tetvr::view
