// The span kernels: the segments of one row of pixels between a cell's front
// and back faces, the renderer's hot loop. Built once per instruction set
// (span_kernel.cpp, see src/CMakeLists.txt) and chosen when the renderer is
// built (RenderOptions::simd, span_dispatch.cpp); the scan converter calls
// the chosen one through a pointer, per span.
#pragma once
#include <cstdint>

#include "render/pixel_geometry.hpp"
#include "tetvr/renderer.hpp"
#include "transfer/preintegrator.hpp"

namespace tetvr::render {

// The two faces of a span, linear along the row: the front face's h and hs
// are fh + fgx dx and fs + fsx dx, with dx = x 2^16 - fX0 (fixed point), and
// the same for the back face (see FacePlane); y: the span's row.
struct SpanFaces {
  double fh, fs, fgx, fsx;
  int64_t fX0;
  double bh, bs, bgx, bsx;
  int64_t bX0;
  int y;
};

// What every span of a frame shares.
struct SpanContext {
  bool parallel = false;
  double cu = 0, invK = 0;  // a pixel's ray direction: a = (x - cu) invK (see ViewTransform)
  const transfer::PreIntegrator* pre = nullptr;
  transfer::PreIntegrator::Tables tables;
  // The frame's surfaces (null: none): a pixel whose segment they cut or
  // split is left to the caller (SpanSegments::special), one wholly behind
  // its surface is dropped before it is integrated (SpanSegments::culled).
  const PixelGeometry* geom = nullptr;
};

// A span's segments, in pixel order (pixels whose segment has no length are left out).
struct SpanSegments {
  static constexpr int kMax = 64;  // pixels per call
  int n = 0;
  int x[kMax];
  float zin[kMax], zout[kMax];
  float rgba[kMax][4];
  int culled = 0;       // pixels whose segment lies behind their opaque surface
  int nSpecial = 0;     // pixels whose segment a surface cuts or splits: special[0 .. nSpecial)
  int special[kMax];
};

// Pixels [x, xEnd) (at most kMax) of a row whose squared ray slope across
// rows is rayB2; `piece`: the TF interval holding all of the cell's values,
// or -1 (PreIntegrator::commonInterval).
using SpanKernel = void (*)(const SpanContext& c, const SpanFaces& f, double rayB2, int piece, int x, int xEnd,
                            SpanSegments& out);

// The kernel of a path (resolved: not Auto).
SpanKernel spanKernel(SimdPath path);

// The kernels built (span_kernel.cpp, one per instruction set).
void spanKernelScalar(const SpanContext&, const SpanFaces&, double, int, int, int, SpanSegments&);
void spanKernelSse2(const SpanContext&, const SpanFaces&, double, int, int, int, SpanSegments&);
void spanKernelAvx2(const SpanContext&, const SpanFaces&, double, int, int, int, SpanSegments&);
void spanKernelAvx512(const SpanContext&, const SpanFaces&, double, int, int, int, SpanSegments&);

}  // namespace tetvr::render
