// tetvr.Surface's core (see surfaces.hpp): the library's boundary,
// isosurface and surface readers on the package's meshes, triangles from
// numpy arrays, and a render's styled surface list. The Python layer
// (python/tetvr/_surfaces.py) has converted the arrays (native dtypes,
// shapes) and checks the styles; the library checks indices and coordinates
// (SurfaceMesh::validate) with messages naming the source.
#include "surfaces.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "tet_mesh.hpp"

namespace nb = nanobind;

namespace tetvr::py {
namespace {

using Strided = nb::ndarray<nb::numpy, nb::ro>;

// Element (i, c) of a 1-D or 2-D numpy array of a native int or float dtype, as a double.
struct Reader {
  Strided a;
  std::string what;
  double at(size_t i, size_t c) const {
    const int64_t off = int64_t(i) * a.stride(0) + (a.ndim() > 1 ? int64_t(c) * a.stride(1) : 0);
    const nb::dlpack::dtype t = a.dtype();
    const auto* p = static_cast<const std::byte*>(a.data()) + off * int64_t(t.bits / 8);
    if (t == nb::dtype<float>()) return *reinterpret_cast<const float*>(p);
    if (t == nb::dtype<double>()) return *reinterpret_cast<const double*>(p);
    if (t == nb::dtype<int32_t>()) return *reinterpret_cast<const int32_t*>(p);
    if (t == nb::dtype<int64_t>()) return double(*reinterpret_cast<const int64_t*>(p));
    if (t == nb::dtype<uint32_t>()) return *reinterpret_cast<const uint32_t*>(p);
    if (t == nb::dtype<uint64_t>()) return double(*reinterpret_cast<const uint64_t*>(p));
    throw nb::type_error((what + ": dtype not supported (float32/64, int32/64, uint32/64)").c_str());
  }
};

Reader readerOf(nb::handle o, const std::string& what, int components) {
  Reader r{{}, what};
  if (!nb::try_cast(o, r.a)) throw nb::type_error((what + ": expected a numpy array of numbers").c_str());
  const bool ok = components == 1 ? r.a.ndim() == 1 : r.a.ndim() == 2 && r.a.shape(1) == size_t(components);
  if (!ok)
    throw nb::value_error((what + ": expected shape (n" + (components == 1 ? std::string(",") : ", " + std::to_string(components)) +
                           ")").c_str());
  return r;
}

nb::ndarray<nb::numpy, float> floatsOf(std::vector<float> v, size_t rows, size_t cols) {
  auto* keep = new std::vector<float>(std::move(v));
  nb::capsule owner(keep, [](void* p) noexcept { delete static_cast<std::vector<float>*>(p); });
  return nb::ndarray<nb::numpy, float>(keep->data(), {rows, cols}, owner);
}

}  // namespace

std::vector<StyledSurface> styledSurfacesOf(const nb::dict& g) {
  std::vector<StyledSurface> out;
  if (!g.contains("surfaces")) return out;
  for (nb::handle item : nb::cast<nb::list>(g["surfaces"])) {
    const nb::tuple t = nb::cast<nb::tuple>(item);
    StyledSurface s{nb::cast<const PySurface*>(t[0]) ? &nb::cast<const PySurface*>(t[0])->mesh : nullptr, {}};
    const auto rgb = nb::cast<std::array<double, 3>>(t[1]);
    s.style.color = {float(rgb[0]), float(rgb[1]), float(rgb[2])};
    s.style.opacity = float(nb::cast<double>(t[2]));
    s.style.ambient = float(nb::cast<double>(t[3]));
    s.style.diffuse = float(nb::cast<double>(t[4]));
    out.push_back(s);
  }
  return out;
}

void bindSurfaces(nb::module_& m) {
  nb::class_<PySurface>(m, "Surface")
      // select "all": the whole boundary; "value" / "range": the faces (point field) or the cells'
      // region (cell field) whose values lie at `lo` (within 1e-6 of the field's range, as the
      // CLI's boundary:FIELD=VALUE) or in [lo, hi] (boundary:FIELD=LO..HI).
      .def_static("boundary",
                  [](const PyTetMesh& t, const std::string& select, double lo, double hi) {
                    nb::gil_scoped_release nogil;
                    PySurface s;
                    if (select == "all") {
                      s.mesh = boundarySurface(t.mesh);
                      s.mesh.source = "boundary";
                      return s;
                    }
                    const bool perCell = !t.mesh.cellScalars.empty();
                    std::vector<float> v;
                    if (perCell) v = t.mesh.cellScalars;
                    else
                      for (const Node& n : t.mesh.nodes) v.push_back(n.s);
                    if (select == "value") {
                      double mn = 1e300, mx = -1e300;
                      for (float x : v)
                        if (std::isfinite(x)) mn = std::min(mn, double(x)), mx = std::max(mx, double(x));
                      const double tol = mx > mn ? 1e-6 * (mx - mn) : 0.0;
                      hi = lo + tol, lo = lo - tol;
                    } else if (select != "range") {
                      throw InputError("boundary: unknown selection '" + select + "'");
                    }
                    BoundarySelection sel;
                    sel.lo = lo, sel.hi = hi;
                    if (perCell) sel.cellValues = &v;
                    else sel.values = &v;
                    s.mesh = boundarySurface(t.mesh, sel);
                    s.mesh.source = "boundary:" + t.mesh.field;
                    return s;
                  },
                  nb::arg("mesh"), nb::arg("select") = "all", nb::arg("lo") = 0.0, nb::arg("hi") = 0.0)
      .def_static("isosurface",
                  [](const PyTetMesh& t, double value) {
                    nb::gil_scoped_release nogil;
                    std::vector<float> v;
                    v.reserve(t.mesh.nodes.size());
                    for (const Node& n : t.mesh.nodes) v.push_back(n.s);
                    PySurface s;
                    s.mesh = isosurface(t.mesh, v, value);
                    computePointNormals(s.mesh);
                    s.mesh.source = "isosurface " + t.mesh.field + "=" + std::to_string(value);
                    return s;
                  })
      .def_static("read",
                  [](const std::string& path) {
                    nb::gil_scoped_release nogil;
                    PySurface s;
                    s.mesh = readSurface(path);
                    return s;
                  })
      .def_static("from_arrays",
                  [](nb::handle points, nb::handle triangles, const std::string& source) {
                    const Reader p = readerOf(points, "points", 3), t = readerOf(triangles, "triangles", 3);
                    PySurface s;
                    s.mesh.source = source;
                    for (size_t i = 0; i < p.a.shape(0); ++i)
                      for (size_t c = 0; c < 3; ++c) s.mesh.points.push_back(float(p.at(i, c)));
                    const double n = double(p.a.shape(0));
                    for (size_t i = 0; i < t.a.shape(0); ++i)
                      for (size_t c = 0; c < 3; ++c) {
                        const double k = t.at(i, c);
                        if (!(k >= 0 && k < n))
                          throw nb::value_error((source + ": triangle " + std::to_string(i) + " has point index " +
                                                 std::to_string(int64_t(k)) + " outside [0, " +
                                                 std::to_string(size_t(n)) + ")").c_str());
                        s.mesh.triangles.push_back(uint32_t(k));
                      }
                    s.mesh.validate();
                    return s;
                  })
      .def_prop_ro("n_points", [](const PySurface& s) { return s.mesh.pointCount(); })
      .def_prop_ro("n_triangles", [](const PySurface& s) { return s.mesh.triangleCount(); })
      .def_prop_ro("source", [](const PySurface& s) { return s.mesh.source; })
      .def_prop_ro("bounds",
                   [](const PySurface& s) {
                     const Bounds b = s.mesh.bounds();
                     return std::array<double, 6>{b.lo.x, b.hi.x, b.lo.y, b.hi.y, b.lo.z, b.hi.z};
                   })
      .def("points", [](const PySurface& s) { return floatsOf(s.mesh.points, s.mesh.pointCount(), 3); })
      .def("triangles", [](const PySurface& s) {
        auto* keep = new std::vector<uint32_t>(s.mesh.triangles);
        nb::capsule owner(keep, [](void* p) noexcept { delete static_cast<std::vector<uint32_t>*>(p); });
        return nb::ndarray<nb::numpy, uint32_t>(keep->data(), {s.mesh.triangleCount(), 3}, owner);
      });

  m.def("surface_color", [](const std::string& text, const std::string& what) {
    const auto c = parseSurfaceColor(text, what);
    return std::array<double, 3>{c[0], c[1], c[2]};
  });

  // A TetMesh of numpy points (n, 3), tets (m, 4) and optional point_scalars (n,) or cell_scalars (m,):
  // a boundary or an isosurface of a mesh given as arrays (the renderer's nodes are float, as here).
  m.def("tet_mesh", [](const nb::dict& d) {
    const Reader p = readerOf(d["points"], "points", 3), t = readerOf(d["tets"], "tets", 4);
    PyTetMesh out;
    TetMesh& mesh = out.mesh;
    const size_t n = p.a.shape(0);
    mesh.nodes.resize(n);
    for (size_t i = 0; i < n; ++i) mesh.nodes[i] = Node{float(p.at(i, 0)), float(p.at(i, 1)), float(p.at(i, 2)), 0.0f};
    if (d.contains("point_scalars")) {
      const Reader s = readerOf(d["point_scalars"], "point data", 1);
      for (size_t i = 0; i < n && i < s.a.shape(0); ++i) mesh.nodes[i].s = float(s.at(i, 0));
    }
    for (size_t c = 0; c < t.a.shape(0); ++c) {
      Cell cell{};
      for (size_t k = 0; k < 4; ++k) cell.v[k] = uint32_t(t.at(c, k));  // checked by tetvr.Mesh
      mesh.cells.push_back(cell);
    }
    if (d.contains("cell_scalars")) {
      const Reader s = readerOf(d["cell_scalars"], "cell data", 1);
      for (size_t c = 0; c < s.a.shape(0); ++c) mesh.cellScalars.push_back(float(s.at(c, 0)));
    }
    if (d.contains("field")) mesh.field = nb::cast<std::string>(d["field"]);
    return out;
  });
}

}  // namespace tetvr::py
