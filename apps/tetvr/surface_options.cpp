#include "surface_options.hpp"

#include <cmath>
#include <iostream>
#include <sstream>

#include "commands.hpp"

namespace tetvr::cli {
namespace {

double parseNumber(const std::string& s, const std::string& what) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    if (used == s.size() && std::isfinite(v)) return v;
  } catch (...) {
  }
  throw InputError(what + ": '" + s + "' is not a finite number");
}

// FIELD=VALUE or FIELD=LO..HI.
void parseFieldValue(const std::string& body, SurfaceSpec& s, bool allowRange, const std::string& what) {
  const auto eq = body.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == body.size())
    throw InputError(what + ": expected FIELD=VALUE" + std::string(allowRange ? " or FIELD=LO..HI" : "") +
                     " after the colon");
  s.field = body.substr(0, eq);
  const std::string v = body.substr(eq + 1);
  const auto dots = v.find("..");
  if (dots != std::string::npos) {
    if (!allowRange) throw InputError(what + ": an isosurface takes one value, not a range");
    s.lo = parseNumber(v.substr(0, dots), what);
    s.hi = parseNumber(v.substr(dots + 2), what);
    if (s.lo > s.hi) throw InputError(what + ": the range's low end exceeds its high end");
    s.range = true;
  } else {
    s.lo = s.hi = parseNumber(v, what);
  }
}

}  // namespace

SurfaceSpec parseSurfaceSpec(const std::string& text, int index) {
  const std::string what = "--surface '" + text + "'";
  SurfaceSpec s;
  s.text = text;
  std::string body = text;
  bool colored = false;
  const auto colon = text.find_last_of(':');
  if (colon != std::string::npos && colon + 1 < text.size()) {
    try {
      s.style.color = parseSurfaceColor(text.substr(colon + 1), what);
      body = text.substr(0, colon);
      colored = true;
    } catch (const InputError&) {
      // Not a colour: the colon belongs to the spec.
    }
  }
  if (body.empty()) throw InputError(what + ": empty surface");
  static const std::array<float, 3> kIsoColors[] = {
      {0.95f, 0.55f, 0.1f}, {0.2f, 0.8f, 0.85f}, {0.8f, 0.25f, 0.75f}, {0.2f, 0.7f, 0.25f}};
  if (body == "boundary") {
    s.kind = SurfaceSpec::Kind::Boundary;
  } else if (body.rfind("boundary:", 0) == 0) {
    s.kind = SurfaceSpec::Kind::Selection;
    parseFieldValue(body.substr(9), s, true, what);
  } else if (body.rfind("iso:", 0) == 0) {
    s.kind = SurfaceSpec::Kind::Iso;
    parseFieldValue(body.substr(4), s, false, what);
    if (!colored) s.style.color = kIsoColors[size_t(index) % 4];
  } else {
    s.kind = SurfaceSpec::Kind::File;
    s.path = body;
  }
  if (!colored && s.kind != SurfaceSpec::Kind::Iso) s.style.color = parseSurfaceColor("bone", what);
  return s;
}

void SurfaceOptions::addTo(CLI::App* cmd) {
  cmd->add_option("--surface", m_texts,
                  "Surface drawn with the volume (repeatable): boundary, boundary:FIELD=VALUE (the boundary faces "
                  "whose nodes all have that value: a wall; FIELD=LO..HI a range; a cell array: the boundary of "
                  "those cells), iso:FIELD=VALUE, or a .vtp/.stl/.obj file; each may end in :COLOR (a name or "
                  "#rrggbb). See docs/surfaces.md");
  cmd->add_option("--surface-opacity", m_opacity,
                  "Opacity of the surfaces: one value for all, or one per --surface, comma-separated (1: opaque, "
                  "the default; below 1: seen through, ordered exactly with the volume)");
}

void SurfaceOptions::parse() {
  m_specs.clear();
  for (size_t i = 0; i < m_texts.size(); ++i) m_specs.push_back(parseSurfaceSpec(m_texts[i], int(i)));
  if (m_opacity.empty()) return;
  if (m_specs.empty()) throw InputError("--surface-opacity given without --surface");
  const std::vector<std::string> items = splitList(m_opacity);
  if (items.size() != 1 && items.size() != m_specs.size())
    throw InputError("--surface-opacity: " + std::to_string(items.size()) + " values for " +
                     std::to_string(m_specs.size()) + " surfaces (give one, or one per --surface)");
  for (size_t i = 0; i < m_specs.size(); ++i) {
    const double a = parseNumber(items[items.size() == 1 ? 0 : i], "--surface-opacity");
    if (!(a > 0 && a <= 1)) throw InputError("--surface-opacity: " + items[items.size() == 1 ? 0 : i] + " must lie in (0, 1]");
    m_specs[i].style.opacity = float(a);
  }
}

bool SurfaceOptions::needsGrids() const {
  for (const auto& s : m_specs)
    if (s.kind == SurfaceSpec::Kind::Selection || s.kind == SurfaceSpec::Kind::Iso) return true;
  return false;
}

std::vector<std::string> SurfaceOptions::inputFiles() const {
  std::vector<std::string> out;
  for (const auto& s : m_specs)
    if (s.kind == SurfaceSpec::Kind::File) out.push_back(s.path);
  return out;
}

void SurfaceOptions::build(const MeshShare& share, const TetrahedralizeOptions& read, Transport& world) {
  m_meshes.assign(m_specs.size(), SurfaceMesh{});
  std::ostringstream summary;
  for (size_t i = 0; i < m_specs.size(); ++i) {
    const SurfaceSpec& s = m_specs[i];
    const std::string what = "--surface '" + s.text + "'";
    SurfaceMesh& out = m_meshes[i];
    switch (s.kind) {
      case SurfaceSpec::Kind::Boundary:
        out = boundarySurface(share.mesh, {}, &world);
        break;
      case SurfaceSpec::Kind::File:
        rootOrFail(world, [&] { out = readSurface(s.path); });
        break;
      case SurfaceSpec::Kind::Selection:
      case SurfaceSpec::Kind::Iso: {
        TetMesh values;
        allOrFail(world, [&] {
          TetrahedralizeOptions o = read;
          o.field = s.field;
          try {
            values = share.field(o);
          } catch (const InputError& e) {
            throw InputError(what + ": " + e.what());
          }
        });
        const bool perCell = !values.cellScalars.empty();
        std::vector<float> v;
        if (perCell) v = values.cellScalars;
        else
          for (const Node& n : values.nodes) v.push_back(n.s);
        // Every rank knows whether the field is per cell (a rank may hold no cells).
        const bool anyCell = world.any(perCell);
        if (s.kind == SurfaceSpec::Kind::Iso) {
          if (anyCell)
            throw SharedInputError(what + ": '" + s.field +
                                   "' is a cell array: an isosurface needs point values (add --cell-to-point)");
          out = isosurface(share.mesh, v, s.lo);
          computePointNormals(out);
        } else {
          double lo = s.lo, hi = s.hi;
          if (!s.range) {
            // FIELD=VALUE: within 1e-6 of the field's range over every rank.
            double mm[2] = {1e300, -1e300};
            for (float x : v)
              if (std::isfinite(x)) mm[0] = std::min(mm[0], double(x)), mm[1] = std::max(mm[1], double(x));
            double mn[1] = {mm[0]}, mx[1] = {mm[1]};
            world.allreduceMin(mn);
            world.allreduceMax(mx);
            const double tol = mx[0] > mn[0] ? 1e-6 * (mx[0] - mn[0]) : 0.0;
            lo = s.lo - tol, hi = s.hi + tol;
          }
          BoundarySelection sel;
          sel.lo = lo, sel.hi = hi;
          if (anyCell) sel.cellValues = &v;
          else sel.values = &v;
          if (anyCell && v.size() != share.mesh.cells.size()) v.assign(share.mesh.cells.size(), 0.0f);
          out = boundarySurface(share.mesh, sel, &world);
        }
        break;
      }
    }
    out.source = s.text;
    uint64_t n[1] = {out.triangleCount()};
    world.allreduce(std::span<uint64_t>(n), ReduceOp::Sum);
    summary << (i ? ", " : "") << "'" << s.text << "' " << n[0] << " triangles";
    if (n[0] == 0 && world.rank() == 0) std::cerr << "tetvr: note: " << what << " has no triangles\n";
  }
  m_summary = summary.str();
}

FrameGeometry SurfaceOptions::frame(const Camera& camera, int width, int height, int threads,
                                    const FrameGeometry& base) const {
  std::vector<StyledSurface> list;
  for (size_t i = 0; i < m_specs.size(); ++i)
    if (m_meshes[i].triangleCount()) list.push_back({&m_meshes[i], m_specs[i].style});
  FrameGeometry g = rasterizeSurfaces(list, camera, width, height, threads);
  g.depthOutOpacity = base.depthOutOpacity;
  g.fragments.insert(g.fragments.end(), base.fragments.begin(), base.fragments.end());
  if (base.opaque.empty()) return g;
  if (g.opaque.empty()) {
    g.opaque = base.opaque;
    return g;
  }
  // Both: the nearer surface per pixel (the given layer's colour defaults to opaque black).
  const size_t n = g.opaque.distance.size();
  for (size_t p = 0; p < n; ++p)
    if (base.opaque.distance[p] < g.opaque.distance[p]) {
      g.opaque.distance[p] = base.opaque.distance[p];
      for (int k = 0; k < 4; ++k)
        g.opaque.rgba[4 * p + size_t(k)] = base.opaque.rgba.empty() ? (k == 3 ? 1.0f : 0.0f) : base.opaque.rgba[4 * p + size_t(k)];
    }
  return g;
}

}  // namespace tetvr::cli
