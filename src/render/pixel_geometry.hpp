// A frame's geometry (tetvr/surfaces.hpp) in the renderer's terms: per pixel
// the depth where the ray stops (the view-axis depth of RaySegment::zin and
// zout, converted from the distance along the ray) and the depths of the
// semi-transparent fragments at which segments are split; per tile of pixels
// the farthest cut, so that a cell wholly behind the surface is dropped
// before it is set up. Built once per frame, the same on every rank (the
// ranks' layers are reduced to the nearest surface of each pixel, their
// fragments gathered), so every rank cuts the segments it makes for any pixel
// at the same depths.
#pragma once
#include <cstdint>
#include <vector>

#include "tetvr/surfaces.hpp"
#include "tetvr/transport.hpp"
#include "view/view_transform.hpp"

namespace tetvr::render {

struct PixelGeometry {
  int width = 0, height = 0;
  bool cuts = false;          // some pixel has an opaque surface
  std::vector<double> cut;    // height * width: depth where the ray stops (+inf: none); empty if !cuts
  std::vector<float> surface; // height * width * 4: premultiplied colour behind the volume; empty if !cuts
  // Fragments, by pixel: those of pixel p are [fragBegin[p], fragBegin[p + 1]),
  // front to back; fragDepth is their view-axis depth (double: the split
  // point) and fragZ the float the merge sees. Empty if there are none.
  std::vector<uint32_t> fragBegin;
  std::vector<double> fragDepth;
  std::vector<float> fragZ;
  std::vector<float> fragRgba;  // 4 per fragment
  // The farthest cut of each kTile x kTile tile (for the cell cull).
  static constexpr int kTile = 16;
  int tilesX = 0, tilesY = 0;
  std::vector<double> tileMax;
  double depthOutOpacity = 0;  // > 0: the frame returns Image::depth

  bool empty() const { return !cuts && fragBegin.empty() && !(depthOutOpacity > 0); }
  bool active() const { return cuts || !fragBegin.empty() || probe; }  // the scan cuts or splits segments
  // Depth out's second pass (render/frame_depth.cpp): every segment goes
  // through the surface path, which reports its values to the sink.
  bool probe = false;
  bool plain(size_t p, double dB) const {  // nothing to cut or split on this pixel's segment
    return !probe && (!cuts || dB <= cut[p]) && (fragBegin.empty() || fragBegin[p] == fragBegin[p + 1]);
  }
  void computeTiles();  // tileMax from cut
  // The farthest cut over pixels [x0, x1] x [y0, y1] (+inf if unknown: too many tiles).
  double farthestCut(int x0, int x1, int y0, int y1) const;
};

// Collective over `t`: this rank's geometry `g` (checked: InputError naming
// what is wrong) merged with every other rank's, for the frame's view.
PixelGeometry preparePixelGeometry(const FrameGeometry& g, const view::ViewTransform& view, Transport& t);

}  // namespace tetvr::render
