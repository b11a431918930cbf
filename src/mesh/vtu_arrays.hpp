// The bulk of a .vtu: its binary arrays as stored (raw, or zlib blocks, each
// after base64 decoding if any) and where their values go in the grid.
// decodeArrays() decodes every block and converts every value on all
// threads, straight into the grid's arrays: no copy of a whole array.
// A sink may select part of an array (a window of values, or some tuples):
// then only the blocks holding selected values are decoded, and a block too
// big to hold (a writer's one block per array) is inflated as a stream and
// kept only where selected, so a rank reading its share of a file holds its
// share only (cooperative reading, docs/parallel.md).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace tetvr::mesh {

enum class Scalar : uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64 };
bool parseScalar(std::string_view name, Scalar& out);
size_t scalarBytes(Scalar s);

// Where an array's values go: the grid holds double, int64 or uint8 values.
struct ValueSink {
  enum class Kind : uint8_t { Double, Int64, Byte };
  Kind kind = Kind::Double;
  void* data = nullptr;  // the first value's place
  size_t count = 0;      // values wanted (the source may hold more)
  int64_t add = 0;       // added to each non-negative Int64 value (a piece's first point)
  // The selection: values [first, first + count) of the array; or, with
  // `pick`, the tuples it lists (sorted, unique; `components` values each)
  // packed one after another (count = pick->size() * components).
  size_t first = 0;
  const std::vector<uint64_t>* pick = nullptr;
  int components = 1;
};

struct EncodedArray {
  std::string what;  // for messages: "Points", "point array 'T'"
  std::string where;  // "appended data at byte N" or "inline at byte N"
  Scalar type = Scalar::Float64;
  bool swap = false;  // stored in the other byte order
  const uint8_t* bytes = nullptr;  // the values, or the compressed blocks back to back
  size_t size = 0;
  struct Block {
    size_t in = 0, inSize = 0;    // compressed bytes in `bytes`
    size_t out = 0, outSize = 0;  // decoded bytes in the array
  };
  std::vector<Block> blocks;  // empty: stored uncompressed
  size_t values = 0;          // how many the array holds
  // Base64 left encoded (bytes is then null): `bytes` [x, y) are decoded
  // bytes [skip64 + x, skip64 + y) of text64 (one chunk, no whitespace),
  // decoded when a task needs them.
  std::string_view text64;
  size_t skip64 = 0;
};

struct ArrayJob {
  EncodedArray source;
  ValueSink sink;
  std::vector<uint8_t> owned;  // base64-decoded bytes that `source.bytes` points into, freed once done
};

// Every job's values into its sink, on `threads` threads. Throws InputError
// ("<file>: <what>: ...") for the first bad job in order (corrupt block,
// value out of range), whichever thread found it.
void decodeArrays(std::vector<ArrayJob>& jobs, int threads, const std::string& file);

}  // namespace tetvr::mesh
