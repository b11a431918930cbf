// tetvr._tetvr: the C++ library as a Python extension (nanobind). The
// Python package (python/tetvr/__init__.py) builds its API on these few
// classes; everything the CLI does with a file, a camera or a transfer
// function goes through the same library calls, so the images are the CLI's
// bit for bit.
//
// Arrays come in as numpy arrays and are read in place (ArrayView) where
// their dtype and layout allow; the Python layer converts the rest. Renders
// release the GIL and run on a worker thread while the calling thread checks
// for signals every 50 ms: Ctrl-C sets the renderer's cancel flag and raises
// KeyboardInterrupt.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "tetvr/camera.hpp"
#include "tetvr/image.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/stats.hpp"
#include "tetvr/transfer.hpp"
#if TETVR_PY_MPI
#include "tetvr/mpi.hpp"
#endif

namespace nb = nanobind;
using namespace tetvr;

namespace {

using AnyArray = nb::ndarray<nb::numpy, nb::ro, nb::c_contig>;
using StridedArray = nb::ndarray<nb::numpy, nb::ro>;

// A numpy array as an ArrayView (no copy): `components` per tuple, the
// components contiguous, any row stride. Throws TypeError / ValueError with
// `what` named.
ArrayView viewOf(const StridedArray& a, int components, const std::string& what) {
  ArrayView v;
  const nb::dlpack::dtype t = a.dtype();
  if (t == nb::dtype<float>()) v.type = ScalarType::Float32;
  else if (t == nb::dtype<double>()) v.type = ScalarType::Float64;
  else if (t == nb::dtype<int32_t>()) v.type = ScalarType::Int32;
  else if (t == nb::dtype<int64_t>()) v.type = ScalarType::Int64;
  else if (t == nb::dtype<uint32_t>()) v.type = ScalarType::UInt32;
  else if (t == nb::dtype<uint64_t>()) v.type = ScalarType::UInt64;
  else throw nb::type_error((what + ": dtype not supported (float32/64, int32/64, uint32/64)").c_str());
  const size_t item = v.elementSize();
  if (components == 1) {
    if (a.ndim() != 1) throw std::invalid_argument(what + ": expected a 1-D array, got " + std::to_string(a.ndim()) + "-D");
    v.count = a.shape(0);
    v.stride = ptrdiff_t(a.stride(0)) * ptrdiff_t(item);
  } else {
    if (a.ndim() != 2 || a.shape(1) != size_t(components))
      throw std::invalid_argument(what + ": expected shape (n, " + std::to_string(components) + ")");
    if (a.shape(0) > 0 && a.stride(1) != 1)
      throw std::invalid_argument(what + ": the " + std::to_string(components) + " components must be contiguous");
    v.count = a.shape(0);
    v.stride = ptrdiff_t(a.stride(0)) * ptrdiff_t(item);
  }
  v.components = components;
  v.data = a.data();
  if (v.count == 0) v.stride = 0;
  return v;
}

// A contiguous numpy copy of `n` values.
template <class T>
nb::ndarray<nb::numpy, T> arrayOf(std::vector<T>&& values, std::initializer_list<size_t> shape) {
  auto* v = new std::vector<T>(std::move(values));
  nb::capsule owner(v, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::ndarray<nb::numpy, T>(v->data(), shape.size(), shape.begin(), owner);
}

std::vector<double> doublesOf(const StridedArray& a, int components, const std::string& what) {
  ArrayView v = viewOf(a, components, what);
  std::vector<double> out(v.count * size_t(components));
  for (size_t i = 0; i < v.count; ++i)
    for (int c = 0; c < components; ++c) out[i * size_t(components) + size_t(c)] = v.at(i, c);
  return out;
}
std::vector<int64_t> integersOf(const StridedArray& a, const std::string& what) {
  ArrayView v = viewOf(a, 1, what);
  if (v.type == ScalarType::Float32 || v.type == ScalarType::Float64)
    throw nb::type_error((what + ": expected an integer array").c_str());
  std::vector<int64_t> out(v.count);
  for (size_t i = 0; i < v.count; ++i) out[i] = v.index(i);
  return out;
}

// The mesh as the library holds it before tetrahedralization (any cells, every array).
struct PyGrid {
  UnstructuredGrid grid;
};
// The renderer's mesh for one field.
struct PyTetMesh {
  TetMesh mesh;
  TetrahedralizeReport report;
  Bounds usedBounds() const {  // the nodes the cells use: what the renderer's bounds are
    Bounds b;
    for (const Cell& c : mesh.cells)
      for (uint32_t v : c.v) b.extend(Vec3(mesh.nodes[v].x, mesh.nodes[v].y, mesh.nodes[v].z));
    return b;
  }
};

std::array<double, 6> boundsOf(const Bounds& b) { return {b.lo.x, b.hi.x, b.lo.y, b.hi.y, b.lo.z, b.hi.z}; }
Bounds boundsFrom(const std::array<double, 6>& a) {
  Bounds b;
  b.extend(Vec3(a[0], a[2], a[4]));
  b.extend(Vec3(a[1], a[3], a[5]));
  return b;
}

RenderOptions optionsFrom(const nb::dict& d) {
  RenderOptions o;
  for (auto [key, value] : d) {
    const std::string k = nb::cast<std::string>(key);
    auto i = [&] { return nb::cast<int>(value); };
    if (k == "width") o.width = i();
    else if (k == "height") o.height = i();
    else if (k == "regions") o.regions = i();
    else if (k == "early_termination") o.earlyTermination = nb::cast<double>(value);
    else if (k == "interleave") o.interleave = parseInterleave(nb::cast<std::string>(value));
    else if (k == "distribution") {
      const std::string s = nb::cast<std::string>(value);
      if (s == "as-given" || s == "as_given") o.distribution = Distribution::AsGiven;
      else if (s == "round-robin" || s == "round_robin") o.distribution = Distribution::RoundRobin;
      else throw InputError("distribution '" + s + "': expected as-given or round-robin");
    } else if (k == "buffer_depth") o.bufferDepth = i();
    else if (k == "buffers") o.buffers = i();
    else if (k == "poll_interval") o.pollInterval = i();
    else if (k == "sync_interval") o.syncInterval = i();
    else if (k == "threads") o.threads = i();
    else if (k == "band_rows") o.bandRows = i();
    else if (k == "simd") o.simd = parseSimdPath(nb::cast<std::string>(value));
    else throw nb::type_error(("unknown render option '" + k + "'").c_str());
  }
  o.validate();
  return o;
}

struct PyRenderer {
  std::unique_ptr<Transport> transport;
  std::unique_ptr<Renderer> renderer;
  std::atomic<bool> cancel{false};
  std::string stats = "{}";

  PyRenderer(const MeshPart& part, const nb::dict& options, int64_t comm) {
    const RenderOptions o = optionsFrom(options);
    if (comm >= 0) {
#if TETVR_PY_MPI
      int init = 0;
      MPI_Initialized(&init);
      if (!init) throw InputError("comm: MPI is not initialised (import mpi4py.MPI first)");
      transport = makeMpiTransport(MPI_Comm_f2c(MPI_Fint(comm)));
#else
      throw InputError("comm: this build of tetvr has no MPI support");
#endif
    }
    nb::gil_scoped_release nogil;
    renderer = std::make_unique<Renderer>(part, o, transport.get());
    renderer->setCancelFlag(&cancel);
  }

  // Runs f on a worker thread without the GIL; Ctrl-C cancels it.
  template <class F>
  void interruptible(F&& f) {
    std::mutex mu;
    std::condition_variable cv;
    bool done = false, interrupted = false;
    std::exception_ptr error;
    cancel = false;
    {
      nb::gil_scoped_release nogil;
      std::thread worker([&] {
        try {
          f();
        } catch (...) {
          error = std::current_exception();
        }
        std::lock_guard lk(mu);
        done = true;
        cv.notify_all();
      });
      std::unique_lock lk(mu);
      while (!done) {
        cv.wait_for(lk, std::chrono::milliseconds(50));
        if (done || interrupted) continue;
        lk.unlock();
        {
          nb::gil_scoped_acquire gil;
          if (PyErr_CheckSignals() != 0) {
            interrupted = true;  // the KeyboardInterrupt (or the handler's exception) is set
            cancel = true;
          }
        }
        lk.lock();
      }
      lk.unlock();
      worker.join();
    }
    cancel = false;
    if (interrupted) throw nb::python_error();
    if (error) std::rethrow_exception(error);
  }

  nb::object render(const std::string& cameraJson, const std::string& tfJson) {
    const Camera cam = parseCamera(cameraJson, "camera");
    const TransferFunction tf = parseTransferFunction(tfJson, "tf");
    Image img;
    interruptible([&] {
      FrameStats st;
      img = renderer->render(cam, tf, &st);
      Transport& t = transport ? *transport : serial;
      StatsRecorder rec;
      rec.addFrame(t, st, {{"camera", cam.toJson()}, {"field", renderer->field()}});
      stats = t.rank() == 0 ? rec.json({})["frames"].back().dump() : frameStatsJson(st, t.rank()).dump();
    });
    if (img.rgba.empty()) return nb::none();
    return nb::cast(arrayOf<float>(std::move(img.rgba), {size_t(img.height), size_t(img.width), 4}));
  }

  SerialTransport serial;
};

// A MeshPart of numpy arrays (the caller keeps them alive for the call).
MeshPart partOf(const nb::dict& d) {
  MeshPart p;
  auto get = [&](const char* k) -> nb::object { return d.contains(k) ? nb::object(d[k]) : nb::none(); };
  if (!get("points").is_none()) p.points = viewOf(nb::cast<StridedArray>(get("points")), 3, "points");
  if (!get("tets").is_none()) p.tets = viewOf(nb::cast<StridedArray>(get("tets")), 4, "tets");
  if (!get("point_scalars").is_none()) p.pointScalars = viewOf(nb::cast<StridedArray>(get("point_scalars")), 1, "point data");
  if (!get("cell_scalars").is_none()) p.cellScalars = viewOf(nb::cast<StridedArray>(get("cell_scalars")), 1, "cell data");
  if (!get("global_ids").is_none()) p.globalNodeIds = viewOf(nb::cast<StridedArray>(get("global_ids")), 1, "global_ids");
  if (!get("field").is_none()) p.field = nb::cast<std::string>(get("field"));
  if (!get("source").is_none()) p.source = nb::cast<std::string>(get("source"));
  const std::string order = get("order").is_none() ? "auto" : nb::cast<std::string>(get("order"));
  if (order == "auto") p.order = NodeOrder::Auto;
  else if (order == "point-index") p.order = NodeOrder::PointIndex;
  else if (order == "coordinates") p.order = NodeOrder::Coordinates;
  else if (order == "global-ids") p.order = NodeOrder::GlobalIds;
  else throw InputError("node order '" + order + "': expected auto, point-index, coordinates or global-ids");
  if (p.points.type != ScalarType::Float32 && p.points.type != ScalarType::Float64 && !p.points.empty())
    throw nb::type_error("points: expected a float array");
  return p;
}

// A copy of the grid's array `name` as (n,) or (n, components).
nb::ndarray<nb::numpy, double> arrayNamed(const std::vector<DataArray>& arrays, const char* kind, const std::string& name) {
  for (auto& a : arrays)
    if (a.name == name) {
      std::vector<double> v = a.values;
      return a.components == 1 ? arrayOf<double>(std::move(v), {a.tuples()})
                               : arrayOf<double>(std::move(v), {a.tuples(), size_t(a.components)});
    }
  throw InputError(std::string("no ") + kind + " array '" + name + "'");
}

bool isFileError(const std::string& m) {
  for (const char* k : {"cannot open", "cannot read", "cannot write", "No such file", "is a directory"})
    if (m.find(k) != std::string::npos) return true;
  return false;
}

// A float32 (H, W, 4) array (any strides) as an Image.
Image imageOf(const StridedArray& img, const char* what) {
  if (img.ndim() != 3 || img.shape(2) != 4 || img.dtype() != nb::dtype<float>())
    throw nb::type_error((std::string(what) + ": expected a float32 array of shape (H, W, 4)").c_str());
  Image im(int(img.shape(1)), int(img.shape(0)));
  const float* d = static_cast<const float*>(img.data());
  for (size_t y = 0; y < img.shape(0); ++y)
    for (size_t x = 0; x < img.shape(1); ++x)
      for (size_t c = 0; c < 4; ++c)
        im.rgba[(y * img.shape(1) + x) * 4 + c] = d[y * size_t(img.stride(0)) + x * size_t(img.stride(1)) + c * size_t(img.stride(2))];
  return im;
}

}  // namespace

NB_MODULE(_tetvr, m) {
  m.doc() = "tetvr's C++ core (use the tetvr package)";
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(isFileError(e.what()) ? PyExc_OSError : PyExc_ValueError, e.what());
    } catch (const Cancelled& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const MemoryError& e) {
      PyErr_SetString(PyExc_MemoryError, e.what());
    }
  });
  m.attr("version") = TETVR_VERSION;
#if TETVR_PY_MPI
  m.attr("mpi") = true;
#else
  m.attr("mpi") = false;
#endif

  nb::class_<PyGrid>(m, "Grid")
      .def_static("read", [](const std::string& path, const std::string& q) {
        nb::gil_scoped_release nogil;
        PyGrid g;
        const bool pvtu = path.size() > 5 && path.compare(path.size() - 5, 5, ".pvtu") == 0;
        g.grid = !q.empty() ? readPlot3d(path, q) : pvtu ? readPvtu(path) : readMesh(path);
        return g;
      }, nb::arg("path"), nb::arg("q") = "")
      .def_static("from_arrays",
                  [](const StridedArray& points, const StridedArray& types, const StridedArray& offsets,
                     const StridedArray& connectivity, const nb::dict& pointData, const nb::dict& cellData,
                     const std::string& source) {
                    PyGrid g;
                    UnstructuredGrid& u = g.grid;
                    u.source = source;
                    u.points = doublesOf(points, 3, "points");
                    for (int64_t t : integersOf(types, "cell types")) {
                      if (t < 0 || t > 255) throw InputError(source + ": cell type " + std::to_string(t) + " out of range");
                      u.types.push_back(uint8_t(t));
                    }
                    u.offsets = integersOf(offsets, "offsets");
                    u.connectivity = integersOf(connectivity, "connectivity");
                    auto arrays = [&](const nb::dict& d, std::vector<DataArray>& out, const char* what) {
                      for (auto [k, v] : d) {
                        DataArray a;
                        a.name = nb::cast<std::string>(k);
                        const StridedArray arr = nb::cast<StridedArray>(v);
                        a.components = arr.ndim() == 2 ? int(arr.shape(1)) : 1;
                        a.values = doublesOf(arr, a.components, std::string(what) + " '" + a.name + "'");
                        out.push_back(std::move(a));
                      }
                    };
                    arrays(pointData, u.pointData, "point data");
                    arrays(cellData, u.cellData, "cell data");
                    u.validate();
                    return g;
                  })
      .def_prop_ro("n_points", [](const PyGrid& g) { return g.grid.pointCount(); })
      .def_prop_ro("n_cells", [](const PyGrid& g) { return g.grid.cellCount(); })
      .def_prop_ro("point_arrays",
                   [](const PyGrid& g) {
                     std::vector<std::string> n;
                     for (auto& a : g.grid.pointData) n.push_back(a.name);
                     return n;
                   })
      .def_prop_ro("cell_arrays",
                   [](const PyGrid& g) {
                     std::vector<std::string> n;
                     for (auto& a : g.grid.cellData) n.push_back(a.name);
                     return n;
                   })
      .def("point_array", [](const PyGrid& g, const std::string& name) { return arrayNamed(g.grid.pointData, "point", name); })
      .def("cell_array", [](const PyGrid& g, const std::string& name) { return arrayNamed(g.grid.cellData, "cell", name); })
      .def("points", [](const PyGrid& g) {
        std::vector<double> v = g.grid.points;
        return arrayOf<double>(std::move(v), {g.grid.pointCount(), 3});
      })
      .def("tetrahedralize",
           [](const PyGrid& g, const std::string& field, bool mergePoints, bool cellToPoint) {
             nb::gil_scoped_release nogil;
             PyTetMesh t;
             t.mesh = tetrahedralize(g.grid, TetrahedralizeOptions{field, mergePoints, cellToPoint}, &t.report);
             return t;
           },
           nb::arg("field"), nb::arg("merge_points") = false, nb::arg("cell_to_point") = false);

  nb::class_<PyTetMesh>(m, "TetMesh")
      .def_prop_ro("n_nodes", [](const PyTetMesh& t) { return t.mesh.nodes.size(); })
      .def_prop_ro("n_cells", [](const PyTetMesh& t) { return t.mesh.cells.size(); })
      .def_prop_ro("field", [](const PyTetMesh& t) { return t.mesh.field; })
      .def_prop_ro("cell_data", [](const PyTetMesh& t) { return !t.mesh.cellScalars.empty(); })
      .def_prop_ro("scalar_range", [](const PyTetMesh& t) { return std::array<double, 2>{t.mesh.scalarMin, t.mesh.scalarMax}; })
      .def_prop_ro("bounds", [](const PyTetMesh& t) { return boundsOf(t.usedBounds()); })
      .def_prop_ro("report",
                   [](const PyTetMesh& t) {
                     nb::dict d;
                     d["input_cells"] = t.report.inputCells, d["tets"] = t.report.tets;
                     d["zero_volume"] = t.report.zeroVolume, d["inverted"] = t.report.inverted;
                     d["lower_dimensional"] = t.report.lowerDimensional, d["merged_points"] = t.report.mergedPoints;
                     d["field_from_cells"] = t.report.fieldFromCells, d["field_is_magnitude"] = t.report.fieldIsMagnitude;
                     return d;
                   })
      .def("points",
           [](const PyTetMesh& t) {
             std::vector<float> v;
             v.reserve(t.mesh.nodes.size() * 3);
             for (auto& n : t.mesh.nodes) v.insert(v.end(), {n.x, n.y, n.z});
             return arrayOf<float>(std::move(v), {t.mesh.nodes.size(), 3});
           })
      .def("tets",
           [](const PyTetMesh& t) {
             std::vector<uint32_t> v;
             v.reserve(t.mesh.cells.size() * 4);
             for (auto& c : t.mesh.cells) v.insert(v.end(), {c.v[0], c.v[1], c.v[2], c.v[3]});
             return arrayOf<uint32_t>(std::move(v), {t.mesh.cells.size(), 4});
           })
      .def("scalars", [](const PyTetMesh& t) {
        std::vector<float> v;
        if (!t.mesh.cellScalars.empty()) v = t.mesh.cellScalars;
        else
          for (auto& n : t.mesh.nodes) v.push_back(n.s);
        const size_t n = v.size();
        return arrayOf<float>(std::move(v), {n});
      });

  nb::class_<PyRenderer>(m, "Renderer")
      .def("__init__",
           [](PyRenderer* self, const PyTetMesh* mesh, const nb::dict& arrays, const nb::dict& options, int64_t comm) {
             MeshPart part = mesh ? viewAsPart(mesh->mesh) : partOf(arrays);
             new (self) PyRenderer(part, options, comm);
           },
           nb::arg("mesh").none(), nb::arg("arrays"), nb::arg("options"), nb::arg("comm"))
      .def("render", &PyRenderer::render)
      .def("set_scalars",
           [](PyRenderer& r, const PyTetMesh* mesh, const nb::dict& arrays) {
             MeshPart part = mesh ? viewAsPart(mesh->mesh) : partOf(arrays);
             nb::gil_scoped_release nogil;
             r.renderer->setScalars(part);
           },
           nb::arg("mesh").none(), nb::arg("arrays"))
      .def("set_image_size", [](PyRenderer& r, int w, int h) { r.renderer->setImageSize(w, h); })
      .def_prop_ro("bounds", [](const PyRenderer& r) { return boundsOf(r.renderer->bounds()); })
      .def_prop_ro("scalar_range",
                   [](const PyRenderer& r) { return std::array<double, 2>{r.renderer->scalarMin(), r.renderer->scalarMax()}; })
      .def_prop_ro("field", [](const PyRenderer& r) { return r.renderer->field(); })
      .def_prop_ro("cell_data", [](const PyRenderer& r) { return r.renderer->cellData(); })
      .def_prop_ro("rank", [](const PyRenderer& r) { return r.transport ? r.transport->rank() : 0; })
      .def_prop_ro("size", [](const PyRenderer& r) { return r.transport ? r.transport->size() : 1; })
      .def_prop_ro("stats_json", [](const PyRenderer& r) { return r.stats; })
      .def_prop_ro("setup", [](const PyRenderer& r) {
        const SetupStats& s = r.renderer->setupStats();
        nb::dict d;
        d["seconds"] = s.seconds, d["input_cells"] = s.inputCells, d["cells"] = s.cells, d["nodes"] = s.nodes;
        d["zero_volume"] = s.zeroVolume, d["inverted"] = s.inverted, d["total_cells"] = s.totalCells;
        d["threads"] = s.threads, d["band_rows"] = s.bandRows, d["thread_note"] = s.threadNote;
        d["simd"] = simdPathName(s.simd);
        return d;
      });

  m.def("preset_camera",
        [](const std::string& view, const std::array<double, 6>& bounds, bool parallel, double aspect) {
          if (!isViewPreset(view))
            throw InputError("unknown view '" + view + "' (expected +x, -x, +y, -y, +z, -z or iso)");
          return presetCamera(view, boundsFrom(bounds), parallel, aspect).toJson().dump();
        });
  m.def("check_camera", [](const std::string& json) { return parseCamera(json, "camera").toJson().dump(); });
  m.def("zoom_camera", [](const std::string& json, double factor) {
    if (!(factor > 0) || !std::isfinite(factor)) throw InputError("zoom must be a positive number");
    Camera c = parseCamera(json, "camera");
    c.zoom(factor);
    return c.toJson().dump();
  });
  m.def("default_tf", [](double lo, double hi, double diagonal) {
    return defaultTransferFunction(lo, hi, diagonal).toJson().dump();
  });
  // A transfer function as the CLI resolves it: tetvr or ParaView JSON text
  // (`source` for messages), --tf-rescale, and the unit distance default.
  m.def("resolve_tf", [](const std::string& text, const std::string& source, double lo, double hi, double diagonal,
                         bool rescale) {
    TransferFunction tf = text.empty() ? defaultTransferFunction(lo, hi, diagonal) : parseTransferFunction(text, source);
    if (rescale) tf.rescale(lo, hi);
    if (tf.unitDistance <= 0) tf.unitDistance = diagonal / 10.0;
    return tf.toJson().dump();
  });
  m.def("load_tf_text", [](const std::string& path) { return loadTransferFunction(path).toJson().dump(); });
  m.def("write_png", [](const StridedArray& img, const std::string& path, const std::array<double, 3>& background) {
    writePng(path, imageOf(img, "to_png"), background);
  });
  // 8-bit RGB (H, W, 3) exactly as PNG output holds it, with the legend
  // drawn when a TF is given (as --legend).
  m.def("composite_rgb8", [](const StridedArray& img, const std::array<double, 3>& background, const std::string& tfJson,
                             const std::string& title, double lo, double hi) {
    const Image im = imageOf(img, "composite_rgb8");
    auto* rgb = new std::vector<unsigned char>(compositeRgb8(im, background));
    if (!tfJson.empty()) drawLegend(*rgb, im.width, im.height, parseTransferFunction(tfJson, "transfer function"), title, lo, hi);
    nb::capsule owner(rgb, [](void* p) noexcept { delete static_cast<std::vector<unsigned char>*>(p); });
    return nb::ndarray<nb::numpy, unsigned char>(rgb->data(), {size_t(im.height), size_t(im.width), 3}, owner);
  });
  // n samples of the TF over [lo, hi]: (n, 4) of r, g, b, opacity.
  m.def("sample_tf", [](const std::string& tfJson, double lo, double hi, int n) {
    if (n < 2 || n > 65536) throw nb::value_error("sample_tf: n must lie in [2, 65536]");
    const TransferFunction tf = parseTransferFunction(tfJson, "transfer function");
    auto* v = new std::vector<double>(size_t(n) * 4);
    for (int i = 0; i < n; ++i) {
      const double s = lo + (hi - lo) * i / (n - 1);
      const auto c = tf.color(s);
      for (int k = 0; k < 3; ++k) (*v)[size_t(i) * 4 + size_t(k)] = c[size_t(k)];
      (*v)[size_t(i) * 4 + 3] = tf.alpha(s);
    }
    nb::capsule owner(v, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
    return nb::ndarray<nb::numpy, double>(v->data(), {size_t(n), 4}, owner);
  });
  m.def("default_threads", [] { return defaultThreadCount(); });
  // The renderer's memory estimate for a part of `tets` cells and a w x h image (bytes).
  m.def("estimate_bytes", [](uint64_t tets, int w, int h, int ranks, bool root) {
    RenderOptions o;
    o.width = w, o.height = h;
    return estimateMeshBytes(tets) + estimateImageBytes(o, ranks, 1, root);
  });
  m.def("available_memory_bytes", [] { return availableMemoryBytes(); });
}
