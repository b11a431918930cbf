// A mesh face's identity for boundary extraction: its corners' exact float
// coordinates, sorted, so the cells on both sides of a face (on one rank or
// two, with or without duplicated seam points) build the same key.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>

namespace tetvr::surface {

struct FaceKey {
  uint32_t corners = 0;           // 3 or 4
  uint32_t bits[4][3] = {};       // each corner's x, y, z as float bits, corners sorted; unused ones 0
  bool operator==(const FaceKey& o) const { return std::memcmp(this, &o, sizeof(FaceKey)) == 0; }
  bool operator<(const FaceKey& o) const { return std::memcmp(this, &o, sizeof(FaceKey)) < 0; }
  uint64_t hash() const {
    // splitmix64 over the words: spreads faces evenly over owner ranks.
    uint64_t h = corners;
    for (const auto& c : bits)
      for (uint32_t w : c) {
        h += 0x9e3779b97f4a7c15ull + w;
        h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
        h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
        h ^= h >> 31;
      }
    return h;
  }
};
static_assert(sizeof(FaceKey) == 52, "FaceKey goes on the wire: 52 bytes");

inline std::array<uint32_t, 3> floatBits(float x, float y, float z) {
  // +0 and -0 are one coordinate.
  const float v[3] = {x + 0.0f, y + 0.0f, z + 0.0f};
  std::array<uint32_t, 3> b;
  std::memcpy(b.data(), v, sizeof v);
  return b;
}

// The key of a face with `n` distinct corners (their float coordinates).
inline FaceKey makeFaceKey(const std::array<uint32_t, 3>* corner, int n) {
  std::array<std::array<uint32_t, 3>, 4> c{};
  for (int i = 0; i < n && i < 4; ++i) c[size_t(i)] = corner[i];
  for (int i = 1; i < n && i < 4; ++i)  // (insertion sort of at most 4)
    for (int j = i; j > 0 && c[size_t(j)] < c[size_t(j - 1)]; --j) std::swap(c[size_t(j)], c[size_t(j - 1)]);
  FaceKey k;
  k.corners = uint32_t(n);
  for (int i = 0; i < n && i < 4; ++i)
    for (int j = 0; j < 3; ++j) k.bits[i][j] = c[size_t(i)][size_t(j)];
  return k;
}

}  // namespace tetvr::surface
