#include "reference/reference_integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

namespace tetvr::test {

Ray pixelRay(const Camera& cam, int W, int H, int i, int j) {
  Vec3 f = normalize(cam.focalPoint - cam.position);
  Vec3 r = normalize(cross(f, cam.viewUp));
  Vec3 u = cross(r, f);
  double nx = 2.0 * (i + 0.5) / W - 1.0, ny = 1.0 - 2.0 * (j + 0.5) / H, aspect = double(W) / H;
  if (cam.parallel) return {cam.position + (nx * cam.parallelScale * aspect) * r + (ny * cam.parallelScale) * u, f};
  double t = std::tan(cam.viewAngle * M_PI / 360.0);
  return {cam.position, normalize(f + (nx * t * aspect) * r + (ny * t) * u)};
}

void integrateSegment(const TransferFunction& tf, double s0, double s1, double L, double C[3], double& T, int minSteps) {
  if (!(L > 0)) return;
  double range = std::max(1e-300, tf.rangeMax() - tf.rangeMin());
  double taumax = 0;
  for (double s : {s0, s1, 0.5 * (s0 + s1)}) taumax = std::max(taumax, tf.tau(s));
  for (auto& o : tf.opacity) taumax = std::max(taumax, o[1] / tf.unitDistance);
  int n = int(std::ceil(std::max({double(minSteps), taumax * L * 200.0, std::fabs(s1 - s0) / range * 2000.0})));
  n = std::min(n, 200000);
  // The pieces between the TF's control points that the segment crosses:
  // within each the colour and opacity are linear, so the midpoint samples
  // never straddle a step (two control points at one s).
  std::vector<double> cuts = {0.0, 1.0};
  if (s1 != s0) {
    auto cut = [&](double s) {
      const double f = (s - s0) / (s1 - s0);
      if (f > 0 && f < 1) cuts.push_back(f);
    };
    for (auto& c : tf.colors) cut(c[0]);
    for (auto& o : tf.opacity) cut(o[0]);
    std::sort(cuts.begin(), cuts.end());
  }
  for (size_t p = 0; p + 1 < cuts.size(); ++p) {
    const double f0 = cuts[p], f1 = cuts[p + 1];
    if (!(f1 > f0)) continue;
    const int m = std::max(8, int(std::ceil(n * (f1 - f0))));
    const double h = L * (f1 - f0) / m;
    for (int k = 0; k < m; ++k) {
      const double f = f0 + (f1 - f0) * (k + 0.5) / m;
      const double s = s0 + (s1 - s0) * f;
      const double a = 1.0 - std::exp(-tf.tau(s) * h);
      auto c = tf.color(s);
      for (int q = 0; q < 3; ++q) C[q] += T * c[size_t(q)] * a;
      T *= 1.0 - a;
    }
  }
}

Image referenceRender(const TetMesh& m, const Camera& cam, const TransferFunction& tf, int W, int H) {
  return referenceRender(m, cam, tf, W, H, ReferenceSurfaces{});
}

Image referenceRender(const TetMesh& m, const Camera& cam, const TransferFunction& tf, int W, int H,
                      const ReferenceSurfaces& sf, std::vector<double>* depthOut) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<ReferenceSurfaces::Fragment>> frags(size_t(W) * size_t(H));
  for (const auto& fr : sf.fragments) frags[size_t(fr.y) * size_t(W) + size_t(fr.x)].push_back(fr);
  if (depthOut) depthOut->assign(size_t(W) * size_t(H), inf);
  struct Tet {
    Vec3 n[4];
    double c[4];
    Vec3 p0, g;
    double s0;
  };
  std::vector<Tet> tets(m.cells.size());
  // Bin the cells by a conservative screen box (own projection, double).
  Vec3 f = normalize(cam.focalPoint - cam.position), r = normalize(cross(f, cam.viewUp)), u = cross(r, f);
  double t = std::tan(cam.viewAngle * M_PI / 360.0), aspect = double(W) / H;
  std::vector<std::vector<uint32_t>> bins(size_t(W) * size_t(H));
  for (size_t ci = 0; ci < m.cells.size(); ++ci) {
    Vec3 P[4];
    double s[4];
    for (int k = 0; k < 4; ++k) {
      const Node& nd = m.nodes[m.cells[ci].v[k]];
      P[k] = Vec3(nd.x, nd.y, nd.z);
      s[k] = m.cellScalars.empty() ? double(nd.s) : double(m.cellScalars[ci]);  // cell data: constant
    }
    Tet& tt = tets[ci];
    static const int fv[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
    for (int q = 0; q < 4; ++q) {
      Vec3 a = P[fv[q][0]], b = P[fv[q][1]], c = P[fv[q][2]];
      Vec3 n = cross(b - a, c - a);
      if (dot(n, P[q] - a) > 0) n = -1.0 * n;  // outward
      tt.n[q] = n;
      tt.c[q] = dot(n, a);
    }
    Vec3 e1 = P[1] - P[0], e2 = P[2] - P[0], e3 = P[3] - P[0];
    double det = dot(e1, cross(e2, e3));
    tt.g = (1.0 / det) * ((s[1] - s[0]) * cross(e2, e3) + (s[2] - s[0]) * cross(e3, e1) + (s[3] - s[0]) * cross(e1, e2));
    tt.p0 = P[0];
    tt.s0 = s[0];
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    bool all = false;
    for (int k = 0; k < 4; ++k) {
      Vec3 d = P[k] - cam.position;
      double x = dot(d, r), y = dot(d, u), z = dot(d, f);
      double px, py;
      if (cam.parallel) {
        px = (x / (cam.parallelScale * aspect) + 1) * W / 2 - 0.5;
        py = (1 - y / cam.parallelScale) * H / 2 - 0.5;
      } else {
        if (z <= 1e-9) {
          all = true;
          break;
        }
        px = (x / (z * t * aspect) + 1) * W / 2 - 0.5;
        py = (1 - y / (z * t)) * H / 2 - 0.5;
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
    struct Seg {
      double t0, t1, s0, s1;
    };
    std::vector<Seg> segs;
    for (int y = row0; y < H; y += step)
      for (int x = 0; x < W; ++x) {
        Ray ray = pixelRay(cam, W, H, x, y);
        segs.clear();
        for (uint32_t ci : bins[size_t(y) * size_t(W) + size_t(x)]) {
          const Tet& tt = tets[ci];
          double t0 = 0, t1 = 1e300;
          bool hit = true;
          for (int q = 0; q < 4 && hit; ++q) {
            double nd = dot(tt.n[q], ray.dir), no = tt.c[q] - dot(tt.n[q], ray.origin);
            if (nd == 0) hit = no >= 0;
            else if (nd > 0) t1 = std::min(t1, no / nd);
            else t0 = std::max(t0, no / nd);
          }
          if (!hit || !(t1 > t0)) continue;
          auto sAt = [&](double tp) { return tt.s0 + dot(tt.g, ray.origin + tp * ray.dir - tt.p0); };
          segs.push_back({t0, t1, sAt(t0), sAt(t1)});
        }
        std::sort(segs.begin(), segs.end(), [](const Seg& a, const Seg& b) { return a.t0 < b.t0; });
        const size_t pix = size_t(y) * size_t(W) + size_t(x);
        const double stop = sf.stop.empty() ? inf : sf.stop[pix];
        // The pieces front to back: segments stopped at `stop` and split at
        // every fragment in front of it; a fragment is a piece of no length
        // (t0 == t1), before a segment that starts where it lies.
        std::vector<double> at;
        for (const auto& fr : frags[pix])
          if (fr.distance < stop) at.push_back(fr.distance);
        std::vector<Seg> pieces;
        for (const Seg& sg : segs) {
          const double t1 = std::min(sg.t1, stop);
          if (!(t1 > sg.t0)) continue;
          auto sAt = [&](double tp) {
            return tp == sg.t0 ? sg.s0 : tp == sg.t1 ? sg.s1 : sg.s0 + (sg.s1 - sg.s0) * (tp - sg.t0) / (sg.t1 - sg.t0);
          };
          std::vector<double> cut = {sg.t0};
          for (double t : at)
            if (t > sg.t0 && t < t1) cut.push_back(t);
          std::sort(cut.begin(), cut.end());
          cut.push_back(t1);
          for (size_t k = 0; k + 1 < cut.size(); ++k) pieces.push_back({cut[k], cut[k + 1], sAt(cut[k]), sAt(cut[k + 1])});
        }
        struct Item {
          double t0, t1;
          const Seg* seg;
          const ReferenceSurfaces::Fragment* frag;
        };
        std::vector<Item> items;
        for (const Seg& pc : pieces) items.push_back({pc.t0, pc.t1, &pc, nullptr});
        for (const auto& fr : frags[pix])
          if (fr.distance < stop) items.push_back({fr.distance, fr.distance, nullptr, &fr});
        std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
          if (a.t0 != b.t0) return a.t0 < b.t0;
          if (a.t1 != b.t1) return a.t1 < b.t1;  // (a fragment before a piece starting at its distance)
          return a.frag && b.frag ? a.frag->distance < b.frag->distance : false;
        });
        double C[3] = {0, 0, 0}, T = 1;
        const double thr = depthOut ? sf.depthOutOpacity : 0.0;  // (no depth asked for: none solved)
        bool reached = false;
        for (const Item& it : items) {
          if (it.frag) {
            if (thr > 0 && !reached && 1 - T * (1 - it.frag->rgba[3]) >= thr) {
              reached = true;
              (*depthOut)[pix] = it.t0;
            }
            for (int q = 0; q < 3; ++q) C[q] += T * it.frag->rgba[q];
            T *= 1 - it.frag->rgba[3];
            continue;
          }
          const Seg& sg = *it.seg;
          const double T0 = T;
          double C0[3] = {C[0], C[1], C[2]};
          integrateSegment(tf, sg.s0, sg.s1, sg.t1 - sg.t0, C, T);
          if (thr > 0 && !reached && 1 - T >= thr) {
            // Bisection on the distance inside the piece, each trial a fresh integral of its front part.
            reached = true;
            double lo = sg.t0, hi = sg.t1;
            for (int k = 0; k < 40; ++k) {
              const double mid = 0.5 * (lo + hi);
              double c2[3] = {C0[0], C0[1], C0[2]}, T2 = T0;
              integrateSegment(tf, sg.s0, sg.s0 + (sg.s1 - sg.s0) * (mid - sg.t0) / (sg.t1 - sg.t0), mid - sg.t0, c2, T2);
              (1 - T2 >= thr ? hi : lo) = mid;
            }
            (*depthOut)[pix] = 0.5 * (lo + hi);
          }
        }
        if (std::isfinite(stop)) {  // the opaque surface behind
          const double* c = sf.color.empty() ? nullptr : &sf.color[pix * 4];
          const double sc[4] = {c ? c[0] : 0.0, c ? c[1] : 0.0, c ? c[2] : 0.0, c ? c[3] : 1.0};
          if (thr > 0 && !reached && 1 - T * (1 - sc[3]) >= thr) {
            reached = true;
            (*depthOut)[pix] = stop;
          }
          for (int q = 0; q < 3; ++q) C[q] += T * sc[q];
          T *= 1 - sc[3];
        }
        float* p = img.pixel(x, y);
        p[0] = float(C[0]), p[1] = float(C[1]), p[2] = float(C[2]), p[3] = float(1 - T);
      }
  };
  std::thread other(work, 1, 2);
  work(0, 2);
  other.join();
  return img;
}

}  // namespace tetvr::test
