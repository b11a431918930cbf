// Plain data types that travel between ranks: a mesh node, a tetrahedral cell
// and a ray segment. Their sizes are part of the wire format and asserted.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

namespace tetvr {

// A mesh node: position and the scalar being rendered (16 bytes, as in the paper).
struct Node {
  float x, y, z, s;
};
static_assert(sizeof(Node) == 16, "Node goes on the wire: 16 bytes");

// A tetrahedron: four node indices, positively oriented (16 bytes).
struct Cell {
  uint32_t v[4];
};
static_assert(sizeof(Cell) == 16, "Cell goes on the wire: 16 bytes");

// A ray segment: the part of one pixel's ray inside one cell (or a merged run of
// cells), with its premultiplied colour and opacity already integrated.
struct RaySegment {
  uint32_t pixel;     // the pixel, packed as (y << 16) | x (images are at most 32768 wide)
  float zin, zout;    // entry and exit depth along the view axis
  float r, g, b, a;   // premultiplied emission and opacity of the segment
  uint32_t order = 0; // its cell's place in the frame's visiting order (only the merge cost depends on it)
};
static_assert(sizeof(RaySegment) == 32, "RaySegment goes on the wire: 32 bytes");
inline uint32_t packPixel(uint32_t x, uint32_t y) { return (y << 16) | x; }
inline uint32_t pixelX(uint32_t p) { return p & 0xffffu; }
inline uint32_t pixelY(uint32_t p) { return p >> 16; }

// An error in user input (a file, a setting): carries a message that names the
// file or option and what is wrong. The CLI prints it and exits non-zero.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

// A file that could not be written (or read) for a reason other than its
// content: a full disk, no permission, a missing folder. The CLI exits 4.
class IoError : public std::runtime_error {
 public:
  explicit IoError(const std::string& what) : std::runtime_error(what) {}
};

// Not enough memory: an allocation failed, or an estimate up front says a
// render cannot fit (the message gives the estimate). The CLI exits 3.
class MemoryError : public std::runtime_error {
 public:
  explicit MemoryError(const std::string& what) : std::runtime_error(what) {}
};

// An error that every rank of a job raised together (rootOrFail,
// allOrFail, collective checks): each rank can exit cleanly. Any other error
// met on one rank must end the job (the CLI calls MPI_Abort), or the other
// ranks would wait for it forever.
struct SharedError {
  virtual ~SharedError() = default;
};
class SharedInputError : public InputError, public SharedError {
 public:
  using InputError::InputError;
};
class SharedIoError : public IoError, public SharedError {
 public:
  using IoError::IoError;
};
class SharedMemoryError : public MemoryError, public SharedError {
 public:
  using MemoryError::MemoryError;
};

// Fault injection for the tests that show a failing rank ends the job:
// with TETVR_FAIL_AT=STAGE:RANK in the environment, that rank throws an
// InputError ("injected failure at STAGE") at that stage. Stages: read,
// distribute, frame (the CLI), gather (inside the renderer, the other
// ranks already in the gather). Costs one getenv per process.
void failPoint(const char* stage, int rank);

// A render stopped by its cancel flag (Renderer::setCancelFlag).
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("render cancelled") {}
};

}  // namespace tetvr
