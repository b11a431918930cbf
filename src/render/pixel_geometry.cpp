#include "render/pixel_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "tetvr/types.hpp"

namespace tetvr::render {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void checkLayer(const OpaqueLayer& o, int W, int H) {
  if (o.empty()) return;
  if (o.width != W || o.height != H || o.distance.size() != size_t(W) * size_t(H))
    throw InputError("opaque layer: " + std::to_string(o.width) + " x " + std::to_string(o.height) + " with " +
                     std::to_string(o.distance.size()) + " distances for an image of " + std::to_string(W) + " x " +
                     std::to_string(H));
  if (!o.rgba.empty() && o.rgba.size() != o.distance.size() * 4)
    throw InputError("opaque layer: " + std::to_string(o.rgba.size()) + " colour values, expected " +
                     std::to_string(o.distance.size() * 4) + " (RGBA per pixel) or none");
  for (size_t p = 0; p < o.distance.size(); ++p) {
    const float d = o.distance[p];
    if (!(d >= 0))  // NaN or negative
      throw InputError("opaque layer: distance " + std::to_string(d) + " at pixel (" + std::to_string(p % size_t(W)) +
                       ", " + std::to_string(p / size_t(W)) + "): expected >= 0 or +inf");
  }
  for (size_t i = 0; i < o.rgba.size(); ++i)
    if (!std::isfinite(o.rgba[i]))
      throw InputError("opaque layer: colour " + std::to_string(o.rgba[i]) + " at pixel (" +
                       std::to_string(i / 4 % size_t(W)) + ", " + std::to_string(i / 4 / size_t(W)) + ")");
}

void checkFragments(const std::vector<SurfaceFragment>& fs, int W, int H) {
  for (size_t i = 0; i < fs.size(); ++i) {
    const SurfaceFragment& f = fs[i];
    const uint32_t x = pixelX(f.pixel), y = pixelY(f.pixel);
    std::string at = "surface fragment " + std::to_string(i) + " (pixel " + std::to_string(x) + ", " + std::to_string(y) + ")";
    if (x >= uint32_t(W) || y >= uint32_t(H))
      throw InputError(at + ": outside the image of " + std::to_string(W) + " x " + std::to_string(H));
    if (!(f.distance >= 0) || !std::isfinite(f.distance))
      throw InputError(at + ": distance " + std::to_string(f.distance) + ", expected finite and >= 0");
    if (!std::isfinite(f.r) || !std::isfinite(f.g) || !std::isfinite(f.b) || !(f.a >= 0 && f.a <= 1))
      throw InputError(at + ": colour (" + std::to_string(f.r) + ", " + std::to_string(f.g) + ", " + std::to_string(f.b) +
                       ", " + std::to_string(f.a) + "), expected finite with alpha in [0, 1]");
  }
}

// A total order on fragments, so the frame does not depend on how they
// were split over the ranks or listed.
bool fragmentBefore(const SurfaceFragment& a, const SurfaceFragment& b) {
  if (a.pixel != b.pixel) return a.pixel < b.pixel;
  if (a.distance != b.distance) return a.distance < b.distance;
  if (a.a != b.a) return a.a < b.a;
  if (a.r != b.r) return a.r < b.r;
  if (a.g != b.g) return a.g < b.g;
  return a.b < b.b;
}

}  // namespace

double PixelGeometry::farthestCut(int x0, int x1, int y0, int y1) const {
  if (!cuts) return kInf;
  const int tx0 = x0 / kTile, tx1 = x1 / kTile, ty0 = y0 / kTile, ty1 = y1 / kTile;
  if ((tx1 - tx0 + 1) * (ty1 - ty0 + 1) > 64) return kInf;  // (large cells are few: not worth the walk)
  double m = -kInf;
  for (int ty = ty0; ty <= ty1; ++ty)
    for (int tx = tx0; tx <= tx1; ++tx) m = std::max(m, tileMax[size_t(ty) * size_t(tilesX) + size_t(tx)]);
  return m;
}

void PixelGeometry::computeTiles() {
  tilesX = (width + kTile - 1) / kTile;
  tilesY = (height + kTile - 1) / kTile;
  tileMax.assign(size_t(tilesX) * size_t(tilesY), -kInf);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double& m = tileMax[size_t(y / kTile) * size_t(tilesX) + size_t(x / kTile)];
      m = std::max(m, cut[size_t(y) * size_t(width) + size_t(x)]);
    }
}

PixelGeometry preparePixelGeometry(const FrameGeometry& g, const view::ViewTransform& view, Transport& t) {
  const int W = view.width(), H = view.height(), P = t.size(), me = t.rank();
  const size_t n = size_t(W) * size_t(H);
  allOrFail(t, [&] {
    checkLayer(g.opaque, W, H);
    checkFragments(g.fragments, W, H);
    if (!(g.depthOutOpacity >= 0 && g.depthOutOpacity <= 1))
      throw InputError("depth-out opacity " + std::to_string(g.depthOutOpacity) + ": expected in (0, 1], or 0 for none");
  });
  PixelGeometry pg;
  pg.width = W, pg.height = H;
  // What the ranks bring: opaque layers, colours, fragments, the threshold.
  uint64_t flags[3] = {uint64_t(!g.opaque.empty()), uint64_t(!g.opaque.empty() && !g.opaque.rgba.empty()),
                       uint64_t(g.fragments.size())};
  double depthOut = g.depthOutOpacity;
  if (P > 1) {
    t.allreduce(std::span<uint64_t>(flags), ReduceOp::Sum);
    t.allreduce(std::span<double>(&depthOut, 1), ReduceOp::Max);
  }
  pg.depthOutOpacity = depthOut;

  // The nearest opaque surface of each pixel over the ranks (distances
  // along the ray), and its colour: the lowest rank's among those at that
  // distance, so a tie is not counted twice.
  std::vector<double> distance;
  if (flags[0]) {
    distance.assign(n, kInf);
    if (!g.opaque.empty())
      for (size_t p = 0; p < n; ++p) distance[p] = double(g.opaque.distance[p]);
    std::vector<double> mine = distance;
    if (P > 1) t.allreduce(std::span<double>(distance), ReduceOp::Min);
    pg.surface.assign(n * 4, 0.0f);
    if (flags[1]) {
      std::vector<double> winner(n, double(P));
      for (size_t p = 0; p < n; ++p)
        if (std::isfinite(distance[p]) && mine[p] == distance[p]) winner[p] = double(me);
      if (P > 1) t.allreduce(std::span<double>(winner), ReduceOp::Min);
      std::vector<double> colour(n * 4, 0.0);
      for (size_t p = 0; p < n; ++p) {
        if (winner[p] != double(me)) continue;
        for (int c = 0; c < 4; ++c)
          colour[p * 4 + size_t(c)] = g.opaque.rgba.empty() ? (c == 3 ? 1.0 : 0.0) : double(g.opaque.rgba[p * 4 + size_t(c)]);
      }
      if (P > 1) t.allreduce(std::span<double>(colour), ReduceOp::Sum);
      for (size_t i = 0; i < n * 4; ++i) pg.surface[i] = float(colour[i]);
    } else {
      for (size_t p = 0; p < n; ++p)
        if (std::isfinite(distance[p])) pg.surface[p * 4 + 3] = 1.0f;  // opaque black
    }
    pg.cuts = true;
    pg.cut.assign(n, kInf);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t p = size_t(y) * size_t(W) + size_t(x);
        if (std::isfinite(distance[p])) pg.cut[p] = distance[p] / view.rayLengthPerDepth(x, y);
      }
    pg.computeTiles();
  }

  // Every rank's fragments on every rank: any rank may make a segment of any
  // pixel, and splits it at the fragments' depths.
  if (flags[2]) {
    std::vector<SurfaceFragment> all;
    if (P > 1) {
      const auto bytes = std::as_bytes(std::span<const SurfaceFragment>(g.fragments));
      std::vector<std::vector<std::byte>> out(size_t(P), std::vector<std::byte>(bytes.begin(), bytes.end()));
      std::vector<std::byte> in = t.allToAll(out, nullptr);
      all.resize(in.size() / sizeof(SurfaceFragment));
      if (!in.empty()) std::memcpy(all.data(), in.data(), all.size() * sizeof(SurfaceFragment));
    } else {
      all = g.fragments;
    }
    // Fragments at or behind the opaque surface are hidden; transparent ones add nothing.
    std::erase_if(all, [&](const SurfaceFragment& f) {
      const size_t p = size_t(pixelY(f.pixel)) * size_t(W) + pixelX(f.pixel);
      return (f.a == 0 && f.r == 0 && f.g == 0 && f.b == 0) || (!distance.empty() && !(double(f.distance) < distance[p]));
    });
    std::sort(all.begin(), all.end(), fragmentBefore);
    if (!all.empty()) {
      pg.fragBegin.assign(n + 1, 0);
      for (const SurfaceFragment& f : all) ++pg.fragBegin[size_t(pixelY(f.pixel)) * size_t(W) + pixelX(f.pixel) + 1];
      for (size_t p = 0; p < n; ++p) pg.fragBegin[p + 1] += pg.fragBegin[p];
      pg.fragDepth.resize(all.size());
      pg.fragZ.resize(all.size());
      pg.fragRgba.resize(all.size() * 4);
      for (size_t i = 0; i < all.size(); ++i) {  // (sorted by pixel: in CSR order already)
        const SurfaceFragment& f = all[i];
        pg.fragDepth[i] = double(f.distance) / view.rayLengthPerDepth(int(pixelX(f.pixel)), int(pixelY(f.pixel)));
        pg.fragZ[i] = float(pg.fragDepth[i]);
        pg.fragRgba[i * 4 + 0] = f.r, pg.fragRgba[i * 4 + 1] = f.g, pg.fragRgba[i * 4 + 2] = f.b, pg.fragRgba[i * 4 + 3] = f.a;
      }
    }
  }
  return pg;
}

}  // namespace tetvr::render
