// How the ranks of one renderer talk to each other: an abstract transport.
// The renderer, the k-d tree, the mesh distribution and the segment exchange
// see only this interface. `tetvr/mpi.hpp` wraps a caller's MPI communicator
// in one; the tests drive several ranks inside one process with an in-process
// transport (threads). This header holds no MPI.
//
// Every rank calls the collectives in the same order. Point-to-point calls
// carry a tag: tags from 0 to 99 belong to tetvr.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace tetvr {

enum class ReduceOp { Sum, Min, Max };

// A non-blocking operation in flight. Only the transport that started it
// reads `handle`; `active` is true from the start until a test completes it.
struct Request {
  uint64_t handle = 0;
  bool active = false;
};

class Transport {
 public:
  virtual ~Transport() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  virtual double wtime() const = 0;

  // --- collectives -----------------------------------------------------------
  virtual void allreduce(std::span<double> values, ReduceOp op) = 0;
  virtual void allreduce(std::span<uint64_t> values, ReduceOp op) = 0;
  virtual void broadcast(std::span<std::byte> data, int root) = 0;
  // Root receives every rank's bytes, concatenated in rank order, and each
  // rank's count in `sizes`; the other ranks receive nothing.
  virtual std::vector<std::byte> gatherBytes(std::span<const std::byte> local, int root,
                                             std::vector<size_t>* sizes) = 0;
  // Rank r sends `out[d]` to every rank d and receives what every rank sent it,
  // concatenated in rank order, with each source's count in `sizes`.
  virtual std::vector<std::byte> allToAll(const std::vector<std::vector<std::byte>>& out,
                                          std::vector<size_t>* sizes) = 0;
  virtual void barrier() = 0;

  // --- point to point (the segment exchange) ---------------------------------
  // A synchronous send: complete once a receive has matched it.
  virtual void issend(Request& r, const void* data, size_t bytes, int dest, int tag) = 0;
  // A receive of at most `capacity` bytes from any rank.
  virtual void irecv(Request& r, void* data, size_t capacity, int tag) = 0;
  // A non-blocking barrier: complete once every rank has entered it.
  virtual void ibarrier(Request& r) = 0;
  // True once `r` is complete (it is then inactive); `bytes` gets a receive's size.
  virtual bool test(Request& r, size_t* bytes = nullptr) = 0;
  // Tests the active requests among `reqs` at once; appends the index and the
  // received size of each completed one. Returns how many completed.
  virtual int testSome(std::span<Request> reqs, std::vector<int>& indices, std::vector<size_t>& bytes) = 0;
  // Cancels a posted receive: true if a message had matched it first (its
  // size in `bytes`), false if it was cancelled. `r` is inactive after.
  virtual bool cancelReceive(Request& r, size_t* bytes) = 0;
  // Blocking transfers of any size (mesh distribution).
  virtual void send(const void* data, size_t bytes, int dest, int tag) = 0;
  virtual void recv(void* data, size_t bytes, int source, int tag) = 0;

  // Threads. A renderer with T threads per rank gives each thread its own
  // channel, a duplicate of this transport (collective, same ranks, messages
  // never meet this transport's), and the threads use their channels at the
  // same time. `concurrent()`: whether duplicates may be used so (for MPI:
  // the library granted MPI_THREAD_SERIALIZED or MULTIPLE).
  virtual bool concurrent() const { return false; }
  virtual std::unique_ptr<Transport> duplicate();

  // --- typed helpers over the collectives ------------------------------------
  void allreduceSum(std::span<double> v) { allreduce(v, ReduceOp::Sum); }
  void allreduceMin(std::span<double> v) { allreduce(v, ReduceOp::Min); }
  void allreduceMax(std::span<double> v) { allreduce(v, ReduceOp::Max); }
  void broadcast(std::span<double> v, int root) { broadcast(std::as_writable_bytes(v), root); }
  // Root receives every rank's values in rank order (values.size() each).
  std::vector<double> gather(std::span<const double> values, int root);
  // Variable-length float arrays to root, concatenated in rank order.
  std::vector<float> gatherFloats(std::span<const float> local, int root);
  std::string broadcastString(const std::string& s, int root);
  // True on every rank if `flag` is true on any.
  bool any(bool flag);
};

// The one-rank transport: collectives are copies, there is no one to talk to.
class SerialTransport final : public Transport {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  double wtime() const override;
  void allreduce(std::span<double>, ReduceOp) override {}
  void allreduce(std::span<uint64_t>, ReduceOp) override {}
  void broadcast(std::span<std::byte>, int) override {}
  std::vector<std::byte> gatherBytes(std::span<const std::byte> local, int, std::vector<size_t>* sizes) override;
  std::vector<std::byte> allToAll(const std::vector<std::vector<std::byte>>& out, std::vector<size_t>* sizes) override;
  void barrier() override {}
  void issend(Request&, const void*, size_t, int, int) override;
  void irecv(Request&, void*, size_t, int) override;
  void ibarrier(Request& r) override { r = {0, true}; }
  bool test(Request& r, size_t* bytes) override;
  int testSome(std::span<Request>, std::vector<int>&, std::vector<size_t>&) override { return 0; }
  bool cancelReceive(Request& r, size_t*) override;
  void send(const void*, size_t, int, int) override;
  void recv(void*, size_t, int, int) override;
  bool concurrent() const override { return true; }
  std::unique_ptr<Transport> duplicate() override { return std::make_unique<SerialTransport>(); }
};

// Runs `f` on rank 0 and shares its outcome: if it threw, every rank throws
// the same kind of error (IoError, std::bad_alloc, else InputError) with the
// same message (so all ranks stop together, none hangs).
void rootOrFail(Transport& transport, const std::function<void()>& f);
// Runs `f` on every rank; if it threw on any, every rank throws the same kind
// of error with the first failing rank's message, naming that rank when P > 1.
void allOrFail(Transport& transport, const std::function<void()>& f);

}  // namespace tetvr
