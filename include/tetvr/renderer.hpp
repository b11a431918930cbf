// The renderer: owns the local mesh and its k-d tree, renders frames.
#pragma once
#include <cstdint>
#include <memory>

#include "tetvr/camera.hpp"
#include "tetvr/collective.hpp"
#include "tetvr/image.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/transfer.hpp"

namespace tetvr {

struct RenderOptions {
  int width = 512, height = 512;
  int regions = 64;                 // k-d tree regions
  double earlyTermination = 0.999;  // a run this opaque hides what is behind it (1: off)
};

struct FrameStats {
  uint64_t cells = 0, culledCells = 0, clippedCells = 0, culledRegions = 0;
  uint64_t segments = 0, merges = 0, dropped = 0, composited = 0, peakRuns = 0;
  double seconds = 0, projectSeconds = 0, scanSeconds = 0, compositeSeconds = 0;
};

class Renderer {
 public:
  Renderer(TetMesh mesh, const RenderOptions& options, Collective* comm = nullptr);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  Image render(const Camera& camera, const TransferFunction& tf, FrameStats* stats = nullptr);
  const TetMesh& mesh() const;
  Bounds bounds() const;  // global bounds of the mesh
  uint64_t treeHash() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

// Peak resident memory of this process in bytes (Linux VmHWM), 0 if unknown.
size_t peakResidentBytes();

}  // namespace tetvr
