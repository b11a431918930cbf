// What a Python frame composites with its volume (issue 24): the opaque
// layer given as distances (depth_in) or as a VTK/OpenGL z-buffer with the
// camera's clipping range, its colour (color_in), and the depth-out
// threshold, read from the numpy arrays the Python layer checked and
// converted (python/tetvr/_geometry.py: float32, native order, any strides,
// values checked, row 0 at the top as every image of the package).
#pragma once
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include "tetvr/camera.hpp"
#include "tetvr/surfaces.hpp"

namespace tetvr::py {

// `geometry` (a dict: "depth", "color", "zbuffer", "near", "far",
// "depth_out"; absent or None: not given) as the frame's geometry for an
// image of width x height seen by `camera`. Throws ValueError / TypeError
// naming the argument on a shape or dtype the Python layer should have
// refused (a defensive check: the core is reached only through it).
FrameGeometry frameGeometryOf(const nanobind::dict& geometry, const Camera& camera, int width, int height);

// Merges `extra` (tetvr's own rasterised surfaces) into `into` (the
// caller's layer): per pixel the nearer opaque surface wins (the caller's
// on a tie); fragments are appended. Both have the frame's size or are empty.
void mergeGeometry(FrameGeometry& into, FrameGeometry&& extra);

}  // namespace tetvr::py
