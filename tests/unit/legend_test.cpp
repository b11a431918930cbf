// The colour legend (--legend): drawn only in its panel in the lower right,
// its bar runs from the TF's colour at the range's low end to the high end,
// the opacity curve rises where the opacity does, and any image size is safe.
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>

#include "tetvr/image.hpp"
#include "tetvr/transfer.hpp"

namespace tetvr {
namespace {

TransferFunction redToBlue() {
  TransferFunction tf;
  tf.colors = {{0.0, 1.0, 0.0, 0.0}, {10.0, 0.0, 0.0, 1.0}};
  tf.opacity = {{0.0, 0.0}, {5.0, 0.0}, {10.0, 1.0}};
  tf.background = {1.0, 1.0, 1.0};
  return tf;
}

std::array<int, 3> at(const std::vector<unsigned char>& rgb, int w, int x, int y) {
  const unsigned char* p = &rgb[(size_t(y) * size_t(w) + size_t(x)) * 3];
  return {p[0], p[1], p[2]};
}

TEST(Legend, DrawsOnlyItsPanelWithTheTfsColoursAndOpacity) {
  const int w = 400, h = 300;
  const std::vector<unsigned char> before(size_t(w) * h * 3, 200);
  std::vector<unsigned char> rgb = before;
  drawLegend(rgb, w, h, redToBlue(), "pressure", 0.0, 10.0);
  // Changed pixels: all in the lower-right quadrant; at least some.
  int changed = 0, minX = w, minY = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (at(rgb, w, x, y) != at(before, w, x, y)) ++changed, minX = std::min(minX, x), minY = std::min(minY, y);
  ASSERT_GT(changed, 1000);
  EXPECT_GT(minX, w / 2);
  EXPECT_GT(minY, h / 2);
  // The bar: find the row of pure TF colours (opaque): red at its left end, blue at its right.
  int barY = -1, left = -1, right = -1;
  for (int y = h - 1; y >= minY && barY < 0; --y) {
    int l = -1, r = -1;
    for (int x = minX; x < w; ++x) {
      auto c = at(rgb, w, x, y);
      if (c[0] > 240 && c[1] < 15 && c[2] < 15 && l < 0) l = x;
      if (c[2] > 240 && c[1] < 15 && c[0] < 15) r = x;
    }
    if (l >= 0 && r > l + 100) barY = y, left = l, right = r;
  }
  ASSERT_GE(barY, 0) << "no bar from red to blue";
  // The middle of the bar is the TF's middle colour (0.5, 0, 0.5), to a pixel's sampling.
  auto mid = at(rgb, w, (left + right) / 2, barY);
  EXPECT_NEAR(mid[0], 128, 4);
  EXPECT_NEAR(mid[2], 128, 4);
  // The opacity curve: nothing above the bar's left half (opacity 0 up to s = 5), drawn over the right end.
  auto columnInk = [&](int x) {
    int n = 0;
    for (int y = minY; y < barY - 8; ++y) n += at(rgb, w, x, y) != at(rgb, w, x, minY);
    return n;
  };
  EXPECT_GT(columnInk(right - 2), columnInk(left + (right - left) / 4) + 10);
}

TEST(Legend, AnyImageSizeIsSafe) {
  for (auto [w, h] : {std::pair{1, 1}, {7, 300}, {300, 7}, {40, 30}, {4000, 16}}) {
    std::vector<unsigned char> rgb(size_t(w) * h * 3, 0);
    drawLegend(rgb, w, h, redToBlue(), "a long field name that is wider than the image", -1e300, 1e300);
  }
  std::vector<unsigned char> wrong(5);
  drawLegend(wrong, 10, 10, redToBlue(), "x", 0, 1);  // a buffer of the wrong size: nothing drawn
  EXPECT_EQ(wrong, std::vector<unsigned char>(5, 0));
}

}  // namespace
}  // namespace tetvr
