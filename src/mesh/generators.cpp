// Built-in meshes: the Kuhn box (analytic tests) and the wing-and-missile scene.
#include <algorithm>
#include <cmath>

#include "tetvr/generate.hpp"

namespace tetvr {
namespace {

// The six Kuhn tetrahedra of a cube with corners c[i], i = x + 2y + 4z: the
// paths 0 -> 7 along the three axes in every order. Conforming across cubes.
template <class F>
void kuhnSplit(const uint32_t c[8], F&& emit) {
  static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (auto& p : perm) {
    int v = 0, w[4];
    w[0] = 0;
    for (int s = 0; s < 3; ++s) {
      v |= 1 << p[s];
      w[s + 1] = v;
    }
    emit(Cell{{c[w[0]], c[w[1]], c[w[2]], c[w[3]]}});
  }
}

void orient(TetMesh& m) {
  for (auto& cell : m.cells) {
    const Node *a = &m.nodes[cell.v[0]], *b = &m.nodes[cell.v[1]], *c = &m.nodes[cell.v[2]], *d = &m.nodes[cell.v[3]];
    Vec3 p(a->x, a->y, a->z), q(b->x, b->y, b->z), r(c->x, c->y, c->z), s(d->x, d->y, d->z);
    if (dot(cross(q - p, r - p), s - p) < 0) std::swap(cell.v[1], cell.v[2]);
  }
}

void finish(TetMesh& m) {
  orient(m);
  m.scalarMin = 1e300, m.scalarMax = -1e300;
  for (auto& n : m.nodes) m.scalarMin = std::min(m.scalarMin, double(n.s)), m.scalarMax = std::max(m.scalarMax, double(n.s));
}

// ---- the wing scene ---------------------------------------------------------
constexpr double kSpan = 1.5, kYm = 0.85, kZm = -0.24, kRm = 0.055, kXm0 = -0.35, kLm = 2.0, kLnose = 0.3;
double xLe(double y) { return 0.35 * y; }
double chord(double y) { return 1.0 - 0.45 * (y / kSpan); }
double halfThick(double xi) {  // NACA 0012, unit chord
  if (xi < 0 || xi > 1) return -1;
  return 5 * 0.12 * (0.2969 * std::sqrt(xi) - 0.1260 * xi - 0.3516 * xi * xi + 0.2843 * xi * xi * xi - 0.1036 * xi * xi * xi * xi);
}
double camber(double xi) { return 0.02 * 4 * xi * (1 - xi); }

bool insideBodies(double x, double y, double z) {
  if (y >= 0 && y <= kSpan) {
    double c = chord(y), xi = (x - xLe(y)) / c;
    double t = halfThick(xi);
    if (t >= 0 && std::fabs(z - camber(xi) * c) <= t * c) return true;
  }
  double ax = x - kXm0;
  if (ax >= 0 && ax <= kLm) {
    double R = ax < kLnose ? kRm * std::sqrt(std::max(0.0, 1 - (1 - ax / kLnose) * (1 - ax / kLnose))) : kRm;
    if ((y - kYm) * (y - kYm) + (z - kZm) * (z - kZm) <= R * R) return true;
  }
  double c = chord(kYm), x0 = xLe(kYm);
  if (std::fabs(y - kYm) <= 0.012 && x >= x0 + 0.2 * c && x <= x0 + 0.6 * c && z >= kZm && z <= 0.0) return true;
  return false;
}

double mach(double x, double y, double z) {
  double M = 0.75;
  double ys = std::clamp(y / kSpan, 0.0, 1.0);
  double win = y <= kSpan ? 1.0 : std::exp(-std::pow((y - kSpan) / 0.08, 2));
  double c = chord(std::min(y, kSpan)), xi = (x - xLe(std::min(y, kSpan))) / c;
  double zc = camber(std::clamp(xi, 0.0, 1.0)) * c;
  // Supersonic pocket over the upper surface, ended by a shock; mild
  // acceleration under the lower surface.
  double xs = 0.62 - 0.12 * ys;
  double dz = std::fabs(z - zc);
  double chordwise = std::exp(-std::pow((xi - 0.35) / 0.3, 2));
  if (z > zc)
    M += 0.42 * win * chordwise * std::exp(-std::pow(dz / (0.3 * c), 2)) * 0.5 * (1 - std::tanh((xi - xs) / 0.015));
  else
    M += 0.10 * win * std::exp(-std::pow((xi - 0.5) / 0.4, 2)) * std::exp(-std::pow(dz / (0.2 * c), 2));
  double rle = std::hypot(x - xLe(std::min(y, kSpan)), z);
  M -= 0.65 * win * std::exp(-std::pow(rle / 0.035, 2));
  // Wake behind the trailing edge.
  double xte = xLe(std::min(y, kSpan)) + c;
  if (x > xte) {
    double wdt = 0.015 + 0.05 * (x - xte);
    M -= 0.25 * win * std::exp(-std::pow((z - 0.02) / wdt, 2)) * std::exp(-(x - xte) / 1.5);
  }
  // Tip vortex, trailing from the tip.
  double xt = xLe(kSpan);
  if (x > xt) {
    double rc = 0.025 + 0.012 * (x - xt);
    double r = std::hypot(y - (kSpan - 0.02), z - 0.03 - 0.04 * (x - xt));
    double q = r / rc;
    M += 0.35 * (q / (1 + q * q)) * std::exp(-(x - xt) / 4) * std::min(1.0, (x - xt) / 0.3);
  }
  // Missile: nose stagnation, acceleration around the body.
  double ax = x - kXm0, rr = std::hypot(y - kYm, z - kZm);
  M -= 0.6 * std::exp(-(ax * ax + rr * rr) / (0.03 * 0.03));
  if (ax > 0 && ax < kLm) M += 0.18 * std::pow(kRm / std::max(rr, kRm), 2) * std::min(1.0, ax / kLnose);
  return std::max(0.0, M);
}

// A 1D graded coordinate distribution: n + 1 points on [a, b], denser where
// `density` is larger (points equidistributed in the integral of the density).
template <class D>
std::vector<double> graded(double a, double b, int n, D&& density) {
  const int fine = 20000;
  std::vector<double> cum(fine + 1, 0.0);
  for (int i = 0; i < fine; ++i) {
    double t = a + (b - a) * (i + 0.5) / fine;
    cum[size_t(i) + 1] = cum[size_t(i)] + density(t);
  }
  std::vector<double> out(size_t(n) + 1);
  size_t j = 0;
  for (int i = 0; i <= n; ++i) {
    double target = cum.back() * i / n;
    while (j + 1 < cum.size() - 1 && cum[j + 1] < target) ++j;
    double f = cum[j + 1] > cum[j] ? (target - cum[j]) / (cum[j + 1] - cum[j]) : 0;
    out[size_t(i)] = a + (b - a) * (double(j) + std::clamp(f, 0.0, 1.0)) / fine;
  }
  out.front() = a, out.back() = b;
  return out;
}

double peak(double t, double lo, double hi, double width, double height) {
  double d = t < lo ? lo - t : (t > hi ? t - hi : 0.0);
  return height / (1.0 + std::pow(d / width, 2));
}

}  // namespace

TetMesh generateKuhnBox(int n, Vec3 lo, Vec3 hi, double c0, Vec3 g) {
  TetMesh m;
  int k = n + 1;
  for (int z = 0; z < k; ++z)
    for (int y = 0; y < k; ++y)
      for (int x = 0; x < k; ++x) {
        Vec3 p(lo.x + (hi.x - lo.x) * x / n, lo.y + (hi.y - lo.y) * y / n, lo.z + (hi.z - lo.z) * z / n);
        m.nodes.push_back({float(p.x), float(p.y), float(p.z), float(c0 + dot(g, p))});
      }
  auto id = [&](int x, int y, int z) { return uint32_t((z * k + y) * k + x); };
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        uint32_t c[8];
        for (int i = 0; i < 8; ++i) c[i] = id(x + (i & 1), y + ((i >> 1) & 1), z + ((i >> 2) & 1));
        kuhnSplit(c, [&](Cell cell) { m.cells.push_back(cell); });
      }
  m.field = "linear";
  finish(m);
  return m;
}

TetMesh generateWing(size_t cells, std::vector<uint8_t>* onBody) {
  if (cells < 1000 || cells > 200000000) throw InputError("generate wing: --cells must lie in [1000, 2e8]");
  const double X0 = -2.0, X1 = 4.5, Y0 = 0.0, Y1 = 3.0, Z0 = -2.0, Z1 = 2.0;
  auto dx = [](double x) { return 1 + peak(x, -0.05, 0.1, 0.04, 18) + peak(x, 0.95, 1.6, 0.06, 10) + peak(x, kXm0, kXm0 + 0.1, 0.03, 12) + peak(x, -0.3, 2.0, 0.5, 3); };
  auto dy = [](double y) { return 1 + peak(y, kSpan - 0.03, kSpan + 0.01, 0.03, 14) + peak(y, kYm - 0.07, kYm + 0.07, 0.03, 14) + peak(y, 0, kSpan, 0.3, 3); };
  auto dz = [](double z) { return 1 + peak(z, -0.07, 0.09, 0.025, 22) + peak(z, kZm - 0.06, kZm + 0.06, 0.02, 16) + peak(z, -0.4, 0.3, 0.3, 3); };
  // Choose the grid so that about `cells` tets remain once the bodies are cut out.
  std::vector<uint8_t> cutNode;  // nodes of the cells cut out (the last build's)
  auto build = [&](double scale, bool count) -> std::pair<size_t, TetMesh> {
    int nx = std::max(4, int(std::lround(2.0 * scale))), ny = std::max(3, int(std::lround(1.0 * scale))),
        nz = std::max(3, int(std::lround(1.3 * scale)));
    auto xs = graded(X0, X1, nx, dx), ys = graded(Y0, Y1, ny, dy), zs = graded(Z0, Z1, nz, dz);
    TetMesh m;
    size_t kept = 0;
    const int kx = nx + 1, ky = ny + 1;
    auto id = [&](int x, int y, int z) { return uint32_t((size_t(z) * size_t(ky) + size_t(y)) * size_t(kx) + size_t(x)); };
    if (!count) {
      m.nodes.resize(size_t(kx) * size_t(ky) * size_t(nz + 1));
      cutNode.assign(m.nodes.size(), 0);
      for (int z = 0; z <= nz; ++z)
        for (int y = 0; y <= ny; ++y)
          for (int x = 0; x <= nx; ++x)
            m.nodes[id(x, y, z)] = {float(xs[size_t(x)]), float(ys[size_t(y)]), float(zs[size_t(z)]),
                                    float(mach(xs[size_t(x)], ys[size_t(y)], zs[size_t(z)]))};
    }
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          uint32_t c[8];
          for (int i = 0; i < 8; ++i) c[i] = id(x + (i & 1), y + ((i >> 1) & 1), z + ((i >> 2) & 1));
          kuhnSplit(c, [&](Cell cell) {
            double px = 0, py = 0, pz = 0;
            for (uint32_t v : cell.v) {
              int vx = int(v % uint32_t(kx)), vy = int((v / uint32_t(kx)) % uint32_t(ky)), vz = int(v / uint32_t(kx * ky));
              px += xs[size_t(vx)], py += ys[size_t(vy)], pz += zs[size_t(vz)];
            }
            if (insideBodies(px / 4, py / 4, pz / 4)) {
              if (!count)
                for (uint32_t v : cell.v) cutNode[v] = 1;
              return;
            }
            ++kept;
            if (!count) m.cells.push_back(cell);
          });
        }
    return {kept, std::move(m)};
  };
  double scale = std::cbrt(double(cells) / (6.0 * 2.0 * 1.0 * 1.3));
  for (int it = 0; it < 3; ++it) {
    size_t got = build(scale, true).first;
    scale *= std::cbrt(double(cells) / double(std::max<size_t>(got, 1)));
  }
  TetMesh m = build(scale, false).second;
  // Drop nodes no cell uses (inside the bodies) and renumber.
  std::vector<uint32_t> remap(m.nodes.size(), UINT32_MAX);
  std::vector<Node> nodes;
  for (auto& cell : m.cells)
    for (auto& v : cell.v) {
      if (remap[v] == UINT32_MAX) {
        remap[v] = uint32_t(nodes.size());
        nodes.push_back(m.nodes[v]);
      }
      v = remap[v];
    }
  m.nodes = std::move(nodes);
  if (onBody) {
    onBody->assign(m.nodes.size(), 0);
    for (size_t i = 0; i < remap.size(); ++i)
      if (remap[i] != UINT32_MAX) (*onBody)[remap[i]] = cutNode[i];
  }
  m.field = "mach";
  finish(m);
  return m;
}

}  // namespace tetvr
