// `--surface` and `--surface-opacity` (tetvr render): which surfaces a frame
// draws with its volume, built once from the mesh as read (each rank from its
// own share) and rasterised per camera into the FrameGeometry the renderer
// composites. docs/surfaces.md describes the specs.
#pragma once
#include <CLI/CLI.hpp>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "tetvr/mesh_share.hpp"
#include "tetvr/surface_mesh.hpp"
#include "tetvr/transport.hpp"

namespace tetvr::cli {

struct SurfaceSpec {
  enum class Kind { Boundary, Selection, File, Iso } kind = Kind::Boundary;
  std::string text;   // as given, for messages
  std::string field;  // Selection, Iso
  double lo = 0, hi = 0;
  bool range = false;  // FIELD=LO..HI (else FIELD=VALUE, within a tolerance)
  std::string path;    // File
  SurfaceStyle style;
};

// Parses one --surface spec: boundary, boundary:FIELD=VALUE, boundary:FIELD=LO..HI,
// iso:FIELD=VALUE or FILE, each with an optional :COLOR. Throws InputError.
SurfaceSpec parseSurfaceSpec(const std::string& text, int index);

class SurfaceOptions {
 public:
  // Adds --surface and --surface-opacity to `cmd`.
  void addTo(CLI::App* cmd);
  // Checks the specs (every rank alike); throws InputError naming the flag.
  void parse();
  bool empty() const { return m_specs.empty(); }
  // Whether building needs the grids kept (a selection or isosurface of a field).
  bool needsGrids() const;
  // The surface files (for the outputs' overwrite check).
  std::vector<std::string> inputFiles() const;
  // Collective: each rank's surfaces from its share (files read on rank 0).
  void build(const MeshShare& share, const TetrahedralizeOptions& read, Transport& world);
  // This rank's surfaces rasterised for one frame, with `base` (a --depth-in
  // layer: each pixel keeps the nearer of the two; its fragments, its
  // depth-out setting).
  FrameGeometry frame(const Camera& camera, int width, int height, int threads, const FrameGeometry& base) const;
  // Per surface, its triangles over the ranks (after build; for the note).
  std::string summary() const { return m_summary; }

 private:
  std::vector<std::string> m_texts;
  std::string m_opacity;
  std::vector<SurfaceSpec> m_specs;
  std::vector<SurfaceMesh> m_meshes;
  std::string m_summary;
};

}  // namespace tetvr::cli
