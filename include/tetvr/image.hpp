// A float RGBA image, premultiplied, row 0 at the top; PNG and NPY output.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace tetvr {

struct Image {
  int width = 0, height = 0;
  std::vector<float> rgba;  // height * width * 4
  // height * width, only for a frame with FrameGeometry::depthOutOpacity > 0
  // (else empty): the distance along each pixel's ray (tetvr/surfaces.hpp)
  // at which its accumulated opacity first reaches that value, +inf if never.
  std::vector<float> depth;
  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0.0f) {}
  float* pixel(int x, int y) { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
  const float* pixel(int x, int y) const { return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4]; }
};

struct TransferFunction;

// The image composited over `background`, as 8-bit RGB (what PNG output holds).
std::vector<unsigned char> compositeRgb8(const Image& img, const std::array<double, 3>& background);
// Draws the colour legend onto 8-bit RGB (w x h): the TF's colours over
// [lo, hi], its opacity curve, `title` and the range (--legend).
void drawLegend(std::vector<unsigned char>& rgb, int w, int h, const TransferFunction& tf, const std::string& title,
                double lo, double hi);
// 8-bit PNG of the image composited over `background`.
void writePng(const std::string& path, const Image& img, const std::array<double, 3>& background);
// 8-bit RGB PNG from raw bytes (for difference images and charts).
void writePngRgb(const std::string& path, int width, int height, const std::vector<unsigned char>& rgb);
// NPY float32, shape (H, W, 4): the premultiplied RGBA of the volume alone.
void writeNpy(const std::string& path, const Image& img);
Image readNpy(const std::string& path);
// Any little-endian float32 NPY of 1 to 3 axes (C order): its values and
// shape (InputError naming the file otherwise); and one written so.
std::vector<float> readNpyFloats(const std::string& path, std::vector<long>& shape);
void writeNpyFloats(const std::string& path, const std::vector<float>& data, const std::vector<long>& shape);

struct ImageDiff {
  double maxAbs = 0, meanAbs = 0, psnr = 0, rmse = 0;
  size_t pixelsOver = 0;  // pixels with an error above the threshold given to diffImages
};
ImageDiff diffImages(const Image& a, const Image& b, double threshold = 0.0);
// A false-colour picture of |a - b| (max over channels), scaled so `scale` is white.
void writeDiffPng(const std::string& path, const Image& a, const Image& b, double scale);

}  // namespace tetvr
