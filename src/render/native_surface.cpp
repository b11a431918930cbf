// A native cell's segment under the frame's surfaces (render/pixel_geometry.hpp):
// stopped at the pixel's opaque surface and split at its fragments, as the
// tetrahedra's (emitSurfacePixel). The ray interval is cut in eye space and
// the reference coordinates at the cut found from the map (exact for affine
// maps, Newton's method for curved ones), so each piece is integrated by
// the native integral like any segment.
#include "render/native_cell.hpp"

#include "mesh/cell_map.hpp"

namespace tetvr::render {

namespace {
// The reference coordinates of depth d on the ray (A, B) within segment s.
void referenceAt(const NativeField& cell, const NativeSegment& s, double d, double A, double B, bool parallel,
                 double r[3]) {
  const double w = (d - s.dIn) / (s.dOut - s.dIn);
  for (int a = 0; a < 3; ++a) r[a] = s.rIn[a] + w * (s.rOut[a] - s.rIn[a]);
  if (cell.affine) return;
  const double p[3] = {parallel ? A : A * d, parallel ? B : B * d, d};
  double guess[3] = {r[0], r[1], r[2]};
  if (!mesh::invertMap(cell.map, p, r, 1e-12)) std::copy(guess, guess + 3, r);
}
}  // namespace

void emitNativeSurface(const FrameContext& f, const NativeField& cell, const NativeSegment& s, double keyIn,
                       double keyOut, int px, int py, double A, double B, double ray, std::vector<RaySegment>& out,
                       ScanCounters& counters) {
  const PixelGeometry& g = *f.spans->geom;
  const bool parallel = f.view->parallel();
  const size_t p = size_t(py) * size_t(g.width) + size_t(px);
  double end = keyOut;
  if (g.cuts && keyOut > g.cut[p]) {
    if (keyIn >= g.cut[p]) {
      ++counters.behindSurface;
      return;
    }
    end = g.cut[p];
  }
  const float zEnd = float(end);
  auto emit = [&](const NativeSegment& piece, float z0, float z1) {
    float rgba[4];
    integrateNative(*f.pre, cell, piece, A, B, parallel, ray, rgba);
    out.push_back({packPixel(uint32_t(px), uint32_t(py)), z0, z1, rgba[0], rgba[1], rgba[2], rgba[3]});
    ++counters.segments;
  };
  NativeSegment piece = s;
  float z0 = float(keyIn);
  auto cutAt = [&](double d, NativeSegment& front) {  // front = piece up to depth d; piece = the rest
    front = piece;
    front.dOut = d;
    referenceAt(cell, s, d, A, B, parallel, front.rOut);
    piece.dIn = d;
    std::copy(front.rOut, front.rOut + 3, piece.rIn);
  };
  if (!g.fragBegin.empty())
    for (uint32_t k = g.fragBegin[p]; k < g.fragBegin[p + 1]; ++k) {
      const float z = g.fragZ[k];
      if (!(z > z0 && z < zEnd)) continue;
      NativeSegment front;
      cutAt(g.fragDepth[k], front);
      emit(front, z0, z);
      z0 = z;
    }
  if (!(z0 < zEnd)) return;
  if (end < keyOut) {
    NativeSegment front;
    cutAt(end, front);
    piece = front;
  }
  emit(piece, z0, zEnd);
}

}  // namespace tetvr::render
