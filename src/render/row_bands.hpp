// The rows of the image one thread of a rank draws.
#pragma once

namespace tetvr::render {

// The image rows one thread draws: bands of `height` rows dealt round robin
// over `count` threads, this thread `index` (count 1: every row). A row's
// segments do not depend on which other rows are drawn (the edge functions
// step exactly in integers, the depths are evaluated per row), so the image
// is the same for any number of threads.
struct RowBands {
  int height = 1 << 30, count = 1, index = 0;
  bool all() const { return count == 1; }
  bool owns(int y) const { return (y / height) % count == index; }
  // The first row >= y that these bands hold.
  int next(int y) const {
    if (all() || owns(y)) return y;
    const int band = y / height, ahead = (index - band % count + count) % count;
    return (band + ahead) * height;
  }
  // The last row of the band that holds row y.
  int bandEnd(int y) const { return all() ? (1 << 30) : (y / height + 1) * height - 1; }
};

}  // namespace tetvr::render
