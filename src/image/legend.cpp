// The colour legend drawn onto 8-bit images (--legend): the colour bar of
// the transfer function over the field's range, its opacity curve above the
// bar, the field's name and the range's ends, on a panel in the lower right.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tetvr/image.hpp"
#include "tetvr/transfer.hpp"

namespace tetvr {

namespace {

constexpr unsigned char kFont[95][7] = {
#include "font5x7.inc"
};

struct Canvas {
  std::vector<unsigned char>& rgb;
  int w, h;
  // Blends colour c over pixel (x, y) with weight a (outside: nothing).
  void blend(int x, int y, const std::array<double, 3>& c, double a) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    unsigned char* p = &rgb[(size_t(y) * size_t(w) + size_t(x)) * 3];
    for (int k = 0; k < 3; ++k) p[k] = (unsigned char)std::lround((1 - a) * p[k] + a * 255.0 * std::clamp(c[size_t(k)], 0.0, 1.0));
  }
  void rect(int x0, int y0, int x1, int y1, const std::array<double, 3>& c, double a) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) blend(x, y, c, a);
  }
  // Text in the 5x7 font at scale s, top-left at (x, y); returns its width.
  int text(int x, int y, const std::string& s, int scale, const std::array<double, 3>& c) {
    int cx = x;
    for (char ch : s) {
      const int g = (ch >= 32 && ch <= 126) ? ch - 32 : '?' - 32;
      for (int row = 0; row < 7; ++row)
        for (int col = 0; col < 5; ++col)
          if (kFont[g][row] & (0x10 >> col)) rect(cx + col * scale, y + row * scale, cx + (col + 1) * scale, y + (row + 1) * scale, c, 1.0);
      cx += 6 * scale;
    }
    return cx - x;
  }
};

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

int legendTextWidth(const std::string& s, int scale) { return int(s.size()) * 6 * scale; }

void drawLegend(std::vector<unsigned char>& rgb, int w, int h, const TransferFunction& tf, const std::string& title,
                double lo, double hi) {
  if (w <= 0 || h <= 0 || rgb.size() != size_t(w) * size_t(h) * 3) return;
  Canvas cv{rgb, w, h};
  const int s = std::max(1, std::min(w, h) / 400 + 1);  // font and line scale
  const int pad = 6 * s, barH = 10 * s, curveH = 28 * s, textH = 7 * s;
  const std::string loText = number(lo), hiText = number(hi);
  const int barW = std::clamp(w * 2 / 5, 60 * s, 360 * s);
  const int panelW = std::max(barW, legendTextWidth(title, s)) + 2 * pad;
  const int panelH = pad + textH + pad / 2 + curveH + barH + pad / 2 + textH + pad;
  const int x0 = w - panelW - pad, y0 = h - panelH - pad;
  // Light text on a dark panel over dark backgrounds, and the reverse.
  double lum = 0;
  {
    const std::array<double, 3>& bg = tf.background;
    lum = 0.2126 * bg[0] + 0.7152 * bg[1] + 0.0722 * bg[2];
  }
  const std::array<double, 3> panel = lum < 0.5 ? std::array<double, 3>{0.05, 0.05, 0.07} : std::array<double, 3>{1, 1, 1};
  const std::array<double, 3> ink = lum < 0.5 ? std::array<double, 3>{0.95, 0.95, 0.95} : std::array<double, 3>{0.05, 0.05, 0.05};
  cv.rect(x0, y0, x0 + panelW, y0 + panelH, panel, 0.7);
  int y = y0 + pad;
  cv.text(x0 + pad, y, title, s, ink);
  y += textH + pad / 2;
  const int bx = x0 + pad;
  const double span = hi > lo && std::isfinite(hi - lo) ? hi - lo : 1.0;
  // Opacity: the area under the curve in the colour, the curve in ink.
  double amax = 0;
  for (int i = 0; i < barW; ++i) amax = std::max(amax, tf.alpha(lo + span * (i + 0.5) / barW));
  const double aScale = amax > 0 ? 1.0 / std::max(amax, 1e-300) : 0.0;
  int prevTop = -1;
  for (int i = 0; i < barW; ++i) {
    const double v = lo + span * (i + 0.5) / barW;
    const double a = std::clamp(tf.alpha(v) * aScale, 0.0, 1.0);
    const int top = y + curveH - int(std::lround(a * (curveH - s)));
    cv.rect(bx + i, top, bx + i + 1, y + curveH, tf.color(v), 0.55);
    const int from = prevTop < 0 ? top : std::min(prevTop, top), to = prevTop < 0 ? top : std::max(prevTop, top);
    cv.rect(bx + i, from, bx + i + 1, to + s, ink, 1.0);
    prevTop = top;
  }
  y += curveH;
  for (int i = 0; i < barW; ++i) cv.rect(bx + i, y, bx + i + 1, y + barH, tf.color(lo + span * (i + 0.5) / barW), 1.0);
  y += barH + pad / 2;
  cv.text(bx, y, loText, s, ink);
  cv.text(bx + barW - legendTextWidth(hiText, s), y, hiText, s, ink);
}

std::vector<unsigned char> compositeRgb8(const Image& img, const std::array<double, 3>& bg) {
  std::vector<unsigned char> rgb(size_t(img.width) * size_t(img.height) * 3);
  for (size_t i = 0; i < size_t(img.width) * size_t(img.height); ++i) {
    const float* p = &img.rgba[i * 4];
    for (int c = 0; c < 3; ++c) {
      double v = p[c] + (1.0 - p[3]) * bg[size_t(c)];
      rgb[i * 3 + size_t(c)] = (unsigned char)std::lround(std::clamp(v, 0.0, 1.0) * 255.0);
    }
  }
  return rgb;
}

}  // namespace tetvr
