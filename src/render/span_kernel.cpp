// The span kernel of one instruction set: this file is compiled once per
// set (src/CMakeLists.txt: TETVR_ISA_NS names it, TETVR_SPAN_KERNEL the
// function, and the set's compiler flags), each build in its own namespace.
#include "render/span_emit.hpp"

#ifndef TETVR_SPAN_KERNEL
#error "span_kernel.cpp is built by src/CMakeLists.txt once per instruction set"
#endif

namespace tetvr::render {

void TETVR_SPAN_KERNEL(const SpanContext& c, const SpanFaces& f, double rayB2, int piece, int x, int xEnd,
                       SpanSegments& out) {
  emitSpan<simd::kWidest>(c, f, rayB2, piece, x, xEnd, out);
}

#if defined(TETVR_SPAN_SCALAR)
// The baseline build also holds the one-lane kernel (the reference path).
void TETVR_SPAN_SCALAR(const SpanContext& c, const SpanFaces& f, double rayB2, int piece, int x, int xEnd,
                       SpanSegments& out) {
  emitSpan<1>(c, f, rayB2, piece, x, xEnd, out);
}
#endif

}  // namespace tetvr::render
