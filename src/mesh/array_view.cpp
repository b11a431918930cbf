// Reading the caller's arrays through ArrayView.
#include <cstring>
#include <stdexcept>

#include "tetvr/mesh_part.hpp"

namespace tetvr {

size_t ArrayView::elementSize() const {
  switch (type) {
    case ScalarType::Float32:
    case ScalarType::Int32:
    case ScalarType::UInt32:
      return 4;
    case ScalarType::UInt8:
      return 1;
    default:
      return 8;
  }
}

namespace {
template <class T>
T load(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
}  // namespace

double ArrayView::at(size_t i, int c) const {
  const unsigned char* p =
      static_cast<const unsigned char*>(data) + ptrdiff_t(i) * tupleStride() + ptrdiff_t(c) * ptrdiff_t(elementSize());
  switch (type) {
    case ScalarType::Float32: return double(load<float>(p));
    case ScalarType::Float64: return load<double>(p);
    case ScalarType::Int32: return double(load<int32_t>(p));
    case ScalarType::Int64: return double(load<int64_t>(p));
    case ScalarType::UInt32: return double(load<uint32_t>(p));
    case ScalarType::UInt64: return double(load<uint64_t>(p));
    case ScalarType::UInt8: return double(load<uint8_t>(p));
  }
  return 0;
}

int64_t ArrayView::index(size_t i, int c) const {
  const unsigned char* p =
      static_cast<const unsigned char*>(data) + ptrdiff_t(i) * tupleStride() + ptrdiff_t(c) * ptrdiff_t(elementSize());
  switch (type) {
    case ScalarType::Int32: return load<int32_t>(p);
    case ScalarType::Int64: return load<int64_t>(p);
    case ScalarType::UInt32: return load<uint32_t>(p);
    case ScalarType::UInt8: return load<uint8_t>(p);
    case ScalarType::UInt64: {
      uint64_t u = load<uint64_t>(p);
      return u > uint64_t(INT64_MAX) ? -1 : int64_t(u);
    }
    case ScalarType::Float32:
    case ScalarType::Float64: {
      double d = at(i, c);
      // Indices given as floats must be whole numbers.
      if (!(d >= -9.2e18 && d <= 9.2e18) || d != double(int64_t(d))) return -1;
      return int64_t(d);
    }
  }
  return -1;
}

}  // namespace tetvr
