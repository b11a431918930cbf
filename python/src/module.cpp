// tetvr._tetvr: the C++ library as a Python extension (nanobind). The
// Python package (python/tetvr/__init__.py) builds its API on these few
// classes; everything the CLI does with a file, a camera or a transfer
// function goes through the same library calls, so the images are the CLI's
// bit for bit.
//
// Arrays come in as numpy arrays and are read in place (ArrayView) where
// their dtype and layout allow; the Python layer converts the rest once, and
// what still cannot be viewed (a stride of 0) is copied here. Anything that
// is not an array of numbers is a TypeError naming the argument; no C++
// exception text (std::bad_cast, std::bad_alloc) reaches Python. Renders
// release the GIL and run on a worker thread while the calling thread checks
// for signals every 50 ms: Ctrl-C sets the renderer's cancel flag and raises
// KeyboardInterrupt. Calls on one renderer are serialised by its lock; over
// several ranks each collective call first checks that the ranks agree on
// its arguments and shares any rank's failure, so all fail together.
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
#include <functional>
#include <mutex>
#include <span>
#include <nlohmann/json.hpp>
#include <thread>

#include "tetvr/camera.hpp"
#include "tetvr/image.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/stats.hpp"
#include "tetvr/transfer.hpp"
#include "geometry.hpp"
#include "surfaces.hpp"
#include "tet_mesh.hpp"
#if TETVR_PY_MPI
#include "tetvr/mpi.hpp"
#endif

namespace nb = nanobind;
using namespace tetvr;
using tetvr::py::PyTetMesh;

namespace {

using StridedArray = nb::ndarray<nb::numpy, nb::ro>;
// Packed copies of arrays an ArrayView cannot describe (a stride of 0, the
// components not adjacent), kept alive for the call that reads them.
using Keep = std::vector<std::vector<std::byte>>;

// What `o` is, for a message: "float16 array of shape (3, 2)", "list".
std::string describe(nb::handle o) {
  if (nb::hasattr(o, "dtype") && nb::hasattr(o, "shape")) {
    const nb::object dtype = o.attr("dtype"), shape = o.attr("shape");
    return "an array of dtype " + std::string(nb::str(dtype).c_str()) + " and shape " + nb::str(shape).c_str();
  }
  return nb::type_name(o.type()).c_str();
}

// `o` as a numpy array of a native-endian integer or float dtype, else a
// TypeError naming `what` (nanobind's own failure is a bare std::bad_cast).
StridedArray arrayArg(nb::handle o, const std::string& what) {
  StridedArray a;
  if (!nb::try_cast(o, a))
    throw nb::type_error((what + ": expected a numpy array of integers or floats (native byte order), got " +
                          describe(o)).c_str());
  return a;
}

// numpy's name of a DLPack dtype: "complex128", "int8", "bool".
std::string dtypeName(const nb::dlpack::dtype& t) {
  const char* kind = "unknown";
  switch (nb::dlpack::dtype_code(t.code)) {
    case nb::dlpack::dtype_code::Int: kind = "int"; break;
    case nb::dlpack::dtype_code::UInt: kind = "uint"; break;
    case nb::dlpack::dtype_code::Float: kind = "float"; break;
    case nb::dlpack::dtype_code::Complex: kind = "complex"; break;
    case nb::dlpack::dtype_code::Bool: return "bool";
    default: break;
  }
  return kind + std::to_string(t.bits);
}

// A numpy array as an ArrayView: `components` per tuple, read in place when
// numpy's strides fit the view (tuples any distance apart, the components
// adjacent), else a packed copy in `keep`. numpy's stride 0 (np.broadcast_to)
// is a real stride, while ArrayView's 0 means "packed": such arrays are
// copied. Throws TypeError / ValueError with `what` named.
ArrayView viewOf(const StridedArray& a, int components, const std::string& what, Keep& keep) {
  ArrayView v;
  const nb::dlpack::dtype t = a.dtype();
  if (t == nb::dtype<float>()) v.type = ScalarType::Float32;
  else if (t == nb::dtype<double>()) v.type = ScalarType::Float64;
  else if (t == nb::dtype<int32_t>()) v.type = ScalarType::Int32;
  else if (t == nb::dtype<int64_t>()) v.type = ScalarType::Int64;
  else if (t == nb::dtype<uint32_t>()) v.type = ScalarType::UInt32;
  else if (t == nb::dtype<uint64_t>()) v.type = ScalarType::UInt64;
  else throw nb::type_error((what + ": dtype " + dtypeName(t) + " not supported (float32/64, int32/64, uint32/64)").c_str());
  const size_t item = v.elementSize();
  if (components == 1) {
    if (a.ndim() != 1) throw nb::value_error((what + ": expected a 1-D array, got " + std::to_string(a.ndim()) + "-D").c_str());
  } else if (a.ndim() != 2 || a.shape(1) != size_t(components)) {
    std::string shape = "(";
    for (size_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
    throw nb::value_error((what + ": expected shape (n, " + std::to_string(components) + "), got " + shape +
                           (a.ndim() == 1 ? ",)" : ")")).c_str());
  }
  v.count = a.shape(0);
  v.components = components;
  v.data = a.data();
  const int64_t row = a.stride(0), col = components > 1 ? a.stride(1) : 1;
  if (v.count <= 1 && col == 1) {
    v.stride = 0;
  } else if (row != 0 && col == 1) {
    v.stride = ptrdiff_t(row) * ptrdiff_t(item);
  } else {
    std::vector<std::byte>& copy = keep.emplace_back(v.count * size_t(components) * item);
    const auto* src = static_cast<const std::byte*>(a.data());
    for (size_t i = 0; i < v.count; ++i)
      for (int c = 0; c < components; ++c)
        std::memcpy(copy.data() + (i * size_t(components) + size_t(c)) * item,
                    src + (ptrdiff_t(i) * row + ptrdiff_t(c) * col) * ptrdiff_t(item), item);
    v.data = copy.data();
    v.stride = 0;
  }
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
  Keep keep;
  ArrayView v = viewOf(a, components, what, keep);
  std::vector<double> out(v.count * size_t(components));
  for (size_t i = 0; i < v.count; ++i)
    for (int c = 0; c < components; ++c) out[i * size_t(components) + size_t(c)] = v.at(i, c);
  return out;
}
std::vector<int64_t> integersOf(const StridedArray& a, const std::string& what) {
  Keep keep;
  ArrayView v = viewOf(a, 1, what, keep);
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

std::array<double, 6> boundsOf(const Bounds& b) { return {b.lo.x, b.hi.x, b.lo.y, b.hi.y, b.lo.z, b.hi.z}; }
Bounds boundsFrom(const std::array<double, 6>& a) {
  Bounds b;
  b.extend(Vec3(a[0], a[2], a[4]));
  b.extend(Vec3(a[1], a[3], a[5]));
  return b;
}

// `v` as a T, else a TypeError naming `what` and what was expected.
template <class T>
T argOf(nb::handle v, const std::string& what, const char* expected) {
  T out{};
  if (!nb::try_cast(v, out)) throw nb::type_error((what + ": expected " + expected + ", got " + describe(v)).c_str());
  return out;
}

RenderOptions optionsFrom(const nb::dict& d) {
  RenderOptions o;
  for (auto [key, value] : d) {
    const std::string k = argOf<std::string>(key, "render option", "a name");
    auto i = [&] { return argOf<int>(value, k, "an integer"); };
    auto text = [&] { return argOf<std::string>(value, k, "a string"); };
    if (k == "width") o.width = i();
    else if (k == "height") o.height = i();
    else if (k == "regions") o.regions = i();
    else if (k == "early_termination") o.earlyTermination = argOf<double>(value, k, "a number");
    else if (k == "interleave") o.interleave = parseInterleave(text());
    else if (k == "distribution") {
      const std::string s = text();
      if (s == "as-given" || s == "as_given") o.distribution = Distribution::AsGiven;
      else if (s == "round-robin" || s == "round_robin") o.distribution = Distribution::RoundRobin;
      else throw InputError("distribution '" + s + "': expected as-given or round-robin");
    } else if (k == "buffer_depth") o.bufferDepth = i();
    else if (k == "buffers") o.buffers = i();
    else if (k == "poll_interval") o.pollInterval = i();
    else if (k == "sync_interval") o.syncInterval = i();
    else if (k == "threads") o.threads = i();
    else if (k == "band_rows") o.bandRows = i();
    else if (k == "simd") o.simd = parseSimdPath(text());
    else if (k == "split_cells") o.splitCells = argOf<bool>(value, k, "True or False");
    else throw nb::type_error(("unknown render option '" + k + "'").c_str());
  }
  o.validate();
  return o;
}

// 64-bit FNV-1a: the same on every rank for the same bytes (std::hash is
// not promised to be).
uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

// Collective: every rank passes the same list of (name, text); if the ranks'
// texts differ for any name (compared as 64-bit hashes), every rank throws the same InputError naming
// them (the CLI shares these from rank 0; the Python API lets each rank pass
// its own, so it checks them instead).
// A text "" where `optional` is set (a rank without cells has no field name)
// agrees with any.
struct Agreed {
  std::string name, text;
  bool optional = false;
};
void agreeOrFail(Transport& t, const char* call, const std::vector<Agreed>& items) {
  std::vector<uint64_t> lo, hi;
  for (const Agreed& a : items) {
    const bool none = a.optional && a.text.empty();
    lo.push_back(none ? UINT64_MAX : fnv1a(a.text));
    hi.push_back(none ? 0 : fnv1a(a.text));
  }
  t.allreduce(std::span<uint64_t>(lo), ReduceOp::Min);
  t.allreduce(std::span<uint64_t>(hi), ReduceOp::Max);
  std::string differ;
  for (size_t i = 0; i < items.size(); ++i)
    if (lo[i] < hi[i]) differ += (differ.empty() ? "" : ", ") + items[i].name;
  if (!differ.empty())
    throw InputError(std::string(call) + ": the " + std::to_string(t.size()) + " ranks disagree on " + differ +
                     " (every rank must pass the same ones)");
}

// Runs `local` (argument checks needing the GIL) and, over several ranks,
// shares its outcome: if it failed on any rank every rank throws, the
// failing rank its own error, the others "rank r: <its message>", so no rank
// is left waiting in a collective the others never reach.
void checkedOnEveryRank(Transport* t, const std::function<void()>& local) {
  std::exception_ptr mine;
  std::string message;
  try {
    local();
  } catch (const std::exception& e) {
    mine = std::current_exception();
    message = e.what();
  }
  if (t && t->size() > 1) {
    nb::gil_scoped_release nogil;
    try {
      allOrFail(*t, [&] {
        if (mine) throw InputError(message);
      });
    } catch (...) {
      if (!mine) throw;
    }
  }
  if (mine) std::rethrow_exception(mine);
}

#if TETVR_PY_MPI
std::unique_ptr<Transport> transportOf(int64_t comm) {
  int init = 0;
  MPI_Initialized(&init);
  if (!init) throw InputError("comm: MPI is not initialised (import mpi4py.MPI first)");
  nb::gil_scoped_release nogil;  // MPI_Comm_dup is collective
  return makeMpiTransport(MPI_Comm_f2c(MPI_Fint(comm)));
}
#endif

MeshPart partOf(const nb::dict& d, Keep& keep);

// Calls on one renderer are serialised by its mutex: Python threads may share
// a Renderer (renders release the GIL), and each call runs whole, in turn.
struct PyRenderer {
  std::unique_ptr<Transport> transport;
  std::unique_ptr<Renderer> renderer;
  std::atomic<bool> cancel{false};
  std::string stats = "{}";
  std::mutex mutex;
  SerialTransport serial;

  Transport* shared() { return transport.get(); }

  // The lock of this renderer, waited for without the GIL (a render holding
  // the lock takes the GIL now and then to check for Ctrl-C).
  std::unique_lock<std::mutex> lock() {
    std::unique_lock<std::mutex> lk(mutex, std::defer_lock);
    if (!lk.try_lock()) {
      nb::gil_scoped_release nogil;
      lk.lock();
    }
    return lk;
  }

  // Collective over `comm` (-1: one process). `error`: a failure the caller
  // found on this rank before the call, shared with every rank.
  PyRenderer(const PyTetMesh* mesh, const nb::dict& arrays, const nb::dict& options, int64_t comm,
             const std::string& error) {
    if (comm >= 0) {
#if TETVR_PY_MPI
      transport = transportOf(comm);
#else
      throw InputError("comm: this build of tetvr has no MPI support");
#endif
    }
    RenderOptions o;
    MeshPart part;
    Keep keep;
    checkedOnEveryRank(shared(), [&] {
      if (!error.empty()) throw InputError(error);
      o = optionsFrom(options);
      part = mesh ? viewAsPart(mesh->mesh) : partOf(arrays, keep);
    });
    nb::gil_scoped_release nogil;
    if (transport && transport->size() > 1) {
      const std::string size = std::to_string(o.width) + "x" + std::to_string(o.height);
      const std::string rest = std::to_string(o.regions) + " " + std::to_string(o.earlyTermination) + " " +
                               std::to_string(int(o.interleave)) + " " + std::to_string(int(o.distribution)) + " " +
                               std::to_string(o.bufferDepth) + " " + std::to_string(o.buffers) + " " +
                               std::to_string(o.pollInterval) + " " + std::to_string(o.syncInterval);
      agreeOrFail(*transport, "Renderer", {{"the image size", size}, {"the render options", rest}});
    }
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

  // One frame of width x height (0 x 0: the current size). Collective; over
  // several ranks every rank must pass the same camera, TF, size and field.
  // `geometry` (None or a dict, see geometry.hpp): what the frame composites
  // with its volume; each rank passes its own, the depth-out threshold must agree.
  nb::object render(const std::string& cameraJson, const std::string& tfJson, int width, int height,
                    const std::string& error, const nb::object& geometry) {
    auto held = lock();
    Camera cam;
    TransferFunction tf;
    FrameGeometry fg;
    std::vector<StyledSurface> styled;  // tetvr's own surfaces, rasterised for this frame
    if (width == 0 && height == 0) width = renderer->options().width, height = renderer->options().height;
    checkedOnEveryRank(shared(), [&] {
      if (!error.empty()) throw InputError(error);
      cam = parseCamera(cameraJson, "camera");
      tf = parseTransferFunction(tfJson, "tf");
      if (!geometry.is_none()) {
        fg = py::frameGeometryOf(nb::cast<nb::dict>(geometry), cam, width, height);
        styled = py::styledSurfacesOf(nb::cast<nb::dict>(geometry));
      }
    });
    const bool withGeometry = !geometry.is_none();
    Image img;
    interruptible([&] {
      Transport& t = transport ? *transport : serial;
      if (t.size() > 1)
        agreeOrFail(t, "render",
                    {{"the image size", std::to_string(width) + "x" + std::to_string(height)},
                     {"the camera", cam.toJson().dump()}, {"the transfer function", tf.toJson().dump()},
                     {"the field", renderer->field(), true},
                     {"the depth_out threshold", std::to_string(fg.depthOutOpacity)}});
      allOrFail(t, [&] {
        renderer->setImageSize(width, height);
        if (!styled.empty())
          py::mergeGeometry(fg, rasterizeSurfaces(styled, cam, width, height, renderer->setupStats().threads));
      });
      FrameStats st;
      img = withGeometry ? renderer->render(cam, tf, fg, &st) : renderer->render(cam, tf, &st);
      StatsRecorder rec;
      rec.addFrame(t, st, {{"camera", cam.toJson()}, {"field", renderer->field()}});
      stats = t.rank() == 0 ? rec.json({})["frames"].back().dump() : frameStatsJson(st, t.rank()).dump();
    });
    if (img.rgba.empty()) return nb::none();
    const size_t h = size_t(img.height), w = size_t(img.width);
    nb::object rgba = nb::cast(arrayOf<float>(std::move(img.rgba), {h, w, 4}));
    if (fg.depthOutOpacity > 0 && img.depth.size() != h * w)
      throw std::runtime_error("render: the frame has no depth image (a defect: depth_out was asked for)");
    if (fg.depthOutOpacity > 0) return nb::make_tuple(rgba, nb::cast(arrayOf<float>(std::move(img.depth), {h, w})));
    return rgba;
  }

  void setScalars(const PyTetMesh* mesh, const nb::dict& arrays, const std::string& error) {
    auto held = lock();
    MeshPart part;
    Keep keep;
    checkedOnEveryRank(shared(), [&] {
      if (!error.empty()) throw InputError(error);
      part = mesh ? viewAsPart(mesh->mesh) : partOf(arrays, keep);
    });
    nb::gil_scoped_release nogil;
    renderer->setScalars(part);
  }
};

// A MeshPart of numpy arrays (the caller keeps them alive for the call).
MeshPart partOf(const nb::dict& d, Keep& keep) {
  MeshPart p;
  auto get = [&](const char* k) -> nb::object { return d.contains(k) ? nb::object(d[k]) : nb::none(); };
  if (!get("points").is_none()) p.points = viewOf(arrayArg(get("points"), "points"), 3, "points", keep);
  if (!get("tets").is_none()) p.tets = viewOf(arrayArg(get("tets"), "tets"), 4, "tets", keep);
  if (!get("point_scalars").is_none()) p.pointScalars = viewOf(arrayArg(get("point_scalars"), "point data"), 1, "point data", keep);
  if (!get("cell_scalars").is_none()) p.cellScalars = viewOf(arrayArg(get("cell_scalars"), "cell data"), 1, "cell data", keep);
  if (!get("global_ids").is_none()) p.globalNodeIds = viewOf(arrayArg(get("global_ids"), "global_ids"), 1, "global_ids", keep);
  if (!get("field").is_none()) p.field = argOf<std::string>(get("field"), "field", "a string");
  if (!get("source").is_none()) p.source = argOf<std::string>(get("source"), "source", "a string");
  const std::string order = get("order").is_none() ? "auto" : argOf<std::string>(get("order"), "order", "a string");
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

// nlohmann's parse errors carry a tag ("[json.exception.parse_error.101] "):
// the message keeps the line, column and reason without it.
std::string withoutJsonTags(std::string m) {
  for (size_t i; (i = m.find("[json.exception.")) != std::string::npos;) {
    const size_t end = m.find("] ", i);
    if (end == std::string::npos) break;
    m.erase(i, end + 2 - i);
  }
  return m;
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
      PyErr_SetString(isFileError(e.what()) ? PyExc_OSError : PyExc_ValueError, withoutJsonTags(e.what()).c_str());
    } catch (const Cancelled& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const MemoryError& e) {
      PyErr_SetString(PyExc_MemoryError, e.what());
    } catch (const std::bad_alloc&) {
      // No std:: text reaches Python: the standard exceptions' what() names
      // the C++ type or function ("std::bad_alloc", "vector::_M_default_append").
      PyErr_SetString(PyExc_MemoryError, "tetvr: out of memory (an allocation failed; try a smaller image or mesh)");
    } catch (const std::length_error&) {
      PyErr_SetString(PyExc_MemoryError, "tetvr: an array would be larger than this machine can address");
    } catch (const std::bad_cast&) {
      PyErr_SetString(PyExc_TypeError, "tetvr: an argument has the wrong type");
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const std::out_of_range& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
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
                  [](nb::handle points, nb::handle types, nb::handle offsets, nb::handle connectivity,
                     const nb::dict& pointData, const nb::dict& cellData, const std::string& source) {
                    PyGrid g;
                    UnstructuredGrid& u = g.grid;
                    u.source = source;
                    u.points = doublesOf(arrayArg(points, "points"), 3, "points");
                    for (int64_t t : integersOf(arrayArg(types, "cell types"), "cell types")) {
                      if (t < 0 || t > 255) throw InputError(source + ": cell type " + std::to_string(t) + " out of range");
                      u.types.push_back(uint8_t(t));
                    }
                    u.offsets = integersOf(arrayArg(offsets, "offsets"), "offsets");
                    u.connectivity = integersOf(arrayArg(connectivity, "connectivity"), "connectivity");
                    auto arrays = [&](const nb::dict& d, std::vector<DataArray>& out, const char* what) {
                      for (auto [k, v] : d) {
                        DataArray a;
                        a.name = argOf<std::string>(k, what, "a name");
                        const StridedArray arr = arrayArg(v, std::string(what) + " '" + a.name + "'");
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

  py::bindSurfaces(m);

  nb::class_<PyRenderer>(m, "Renderer")
      .def(nb::init<const PyTetMesh*, const nb::dict&, const nb::dict&, int64_t, const std::string&>(),
           nb::arg("mesh").none(), nb::arg("arrays"), nb::arg("options"), nb::arg("comm"), nb::arg("error") = "")
      .def("render", &PyRenderer::render, nb::arg("camera"), nb::arg("tf"), nb::arg("width") = 0,
           nb::arg("height") = 0, nb::arg("error") = "", nb::arg("geometry").none() = nb::none())
      .def("set_scalars", &PyRenderer::setScalars, nb::arg("mesh").none(), nb::arg("arrays"), nb::arg("error") = "")
      .def_prop_ro("bounds", [](PyRenderer& r) { auto l = r.lock(); return boundsOf(r.renderer->bounds()); })
      .def_prop_ro("scalar_range",
                   [](PyRenderer& r) {
                     auto l = r.lock();
                     return std::array<double, 2>{r.renderer->scalarMin(), r.renderer->scalarMax()};
                   })
      .def_prop_ro("field", [](PyRenderer& r) { auto l = r.lock(); return r.renderer->field(); })
      .def_prop_ro("cell_data", [](PyRenderer& r) { auto l = r.lock(); return r.renderer->cellData(); })
      .def_prop_ro("image_size",
                   [](PyRenderer& r) {
                     auto l = r.lock();
                     return std::array<int, 2>{r.renderer->options().width, r.renderer->options().height};
                   })
      .def_prop_ro("rank", [](const PyRenderer& r) { return r.transport ? r.transport->rank() : 0; })
      .def_prop_ro("size", [](const PyRenderer& r) { return r.transport ? r.transport->size() : 1; })
      .def_prop_ro("stats_json", [](PyRenderer& r) { auto l = r.lock(); return r.stats; })
      .def_prop_ro("setup", [](PyRenderer& r) {
        auto l = r.lock();
        const SetupStats& s = r.renderer->setupStats();
        nb::dict d;
        d["seconds"] = s.seconds, d["input_cells"] = s.inputCells, d["cells"] = s.cells, d["nodes"] = s.nodes;
        d["zero_volume"] = s.zeroVolume, d["inverted"] = s.inverted, d["total_cells"] = s.totalCells;
        d["threads"] = s.threads, d["band_rows"] = s.bandRows, d["thread_note"] = s.threadNote;
        d["simd"] = simdPathName(s.simd);
        return d;
      });
  // A rank that failed before it could construct its Renderer takes part in
  // the construction's first collective with its error, so the other ranks
  // fail with it instead of waiting (see PyRenderer's constructor).
  m.def("fail_renderer_setup", [](int64_t comm, const std::string& error) {
#if TETVR_PY_MPI
    std::unique_ptr<Transport> t = transportOf(comm);
    checkedOnEveryRank(t.get(), [&] { throw InputError(error); });
#else
    (void)comm;
    throw InputError(error);
#endif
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
