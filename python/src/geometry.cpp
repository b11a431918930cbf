// The numpy arrays of a frame's geometry as the library's FrameGeometry
// (see geometry.hpp). The Python layer has checked the values (finite
// colours, distances >= 0 or +inf, a z-buffer in [0, 1], the clipping range)
// and made each a native float32 array; strides are read as they come (0
// from np.broadcast_to included), so every layout gives the packed array's
// frame bit for bit.
#include "geometry.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace nb = nanobind;

namespace tetvr::py {
namespace {

using FloatArray = nb::ndarray<nb::numpy, nb::ro>;

std::string shapeText(const FloatArray& a) {
  std::string s = "(";
  for (size_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// `o` (float32, shape height x width [x channels]) packed, row 0 first.
std::vector<float> packed(nb::handle o, const char* what, int width, int height, int channels) {
  FloatArray a;
  if (!nb::try_cast(o, a) || a.dtype() != nb::dtype<float>())
    throw nb::type_error((std::string(what) + ": expected a float32 numpy array").c_str());
  const bool ok = channels == 1 ? a.ndim() == 2 : a.ndim() == 3 && a.shape(2) == size_t(channels);
  if (!ok || a.shape(0) != size_t(height) || a.shape(1) != size_t(width))
    throw nb::value_error((std::string(what) + ": expected shape (" + std::to_string(height) + ", " +
                           std::to_string(width) + (channels == 1 ? "" : ", " + std::to_string(channels)) +
                           ") for a " + std::to_string(width) + "x" + std::to_string(height) + " image, got " +
                           shapeText(a)).c_str());
  std::vector<float> out(size_t(width) * size_t(height) * size_t(channels));
  const float* d = static_cast<const float*>(a.data());
  const int64_t sy = a.stride(0), sx = a.stride(1), sc = channels == 1 ? 0 : a.stride(2);
  size_t k = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c) out[k++] = d[int64_t(y) * sy + int64_t(x) * sx + int64_t(c) * sc];
  return out;
}

bool given(const nb::dict& g, const char* key) { return g.contains(key) && !nb::object(g[key]).is_none(); }

}  // namespace

FrameGeometry frameGeometryOf(const nb::dict& g, const Camera& camera, int width, int height) {
  FrameGeometry fg;
  if (given(g, "depth") && given(g, "zbuffer"))
    throw nb::value_error("depth_in and zbuffer: give one of them (both say where the opaque surfaces are)");
  if (given(g, "depth")) {
    fg.opaque = OpaqueLayer(width, height);
    fg.opaque.distance = packed(g["depth"], "depth_in", width, height, 1);
  } else if (given(g, "zbuffer")) {
    // VTK's z-buffer has row 0 at the bottom; the Python API's, as its images, at the top.
    std::vector<float> z = packed(g["zbuffer"], "zbuffer", width, height, 1), flipped(z.size());
    for (int y = 0; y < height; ++y)
      std::copy_n(z.begin() + ptrdiff_t(y) * width, width, flipped.begin() + ptrdiff_t(height - 1 - y) * width);
    const double near = nb::cast<double>(g["near"]), far = nb::cast<double>(g["far"]);
    fg.opaque = opaqueFromZBuffer(flipped.data(), width, height, camera, near, far);
  }
  if (given(g, "color")) {
    if (fg.opaque.empty()) throw nb::value_error("color_in: needs depth_in or zbuffer (where the surfaces are)");
    fg.opaque.rgba = packed(g["color"], "color_in", width, height, 4);
  }
  if (given(g, "depth_out")) fg.depthOutOpacity = nb::cast<double>(g["depth_out"]);
  return fg;
}

void mergeGeometry(FrameGeometry& into, FrameGeometry&& extra) {
  for (const SurfaceFragment& f : extra.fragments) into.fragments.push_back(f);
  if (extra.opaque.empty()) return;
  if (into.opaque.empty()) {
    into.opaque = std::move(extra.opaque);
    return;
  }
  OpaqueLayer& a = into.opaque;
  const OpaqueLayer& b = extra.opaque;
  const size_t n = a.distance.size();
  // A layer without colours is opaque black where it has a surface.
  auto colorOf = [](const OpaqueLayer& l, size_t i, float* rgba) {
    if (l.rgba.empty()) {
      rgba[0] = rgba[1] = rgba[2] = 0.0f, rgba[3] = 1.0f;
    } else {
      for (int c = 0; c < 4; ++c) rgba[c] = l.rgba[i * 4 + size_t(c)];
    }
  };
  if (a.rgba.empty() && !b.rgba.empty()) {
    a.rgba.assign(n * 4, 0.0f);
    for (size_t i = 0; i < n; ++i)
      if (std::isfinite(a.distance[i])) a.rgba[i * 4 + 3] = 1.0f;
  }
  for (size_t i = 0; i < n; ++i)
    if (b.distance[i] < a.distance[i]) {
      a.distance[i] = b.distance[i];
      if (!a.rgba.empty()) colorOf(b, i, &a.rgba[i * 4]);
    }
}

}  // namespace tetvr::py
