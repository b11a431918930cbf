// An in-process transport: P ranks as P threads of one process, with MPI's
// matching rules (synchronous sends complete when matched, receives from any
// rank or one, messages from one rank to another never overtake, a
// non-blocking barrier). It lets the exchange, the termination detection,
// the k-d tree and the image partition be unit-tested at any P without
// mpiexec. If one rank throws, every other rank's next call throws too, so a
// failing test ends instead of hanging.
#pragma once
#include <functional>
#include <memory>

#include "tetvr/transport.hpp"

namespace tetvr::comm {

class LocalGroup {
 public:
  explicit LocalGroup(int size);
  ~LocalGroup();
  int size() const;
  // The transport of one rank (each rank's thread uses its own).
  std::unique_ptr<Transport> transport(int rank);
  // Stops every rank: their next transport call throws.
  void abort();
  // One group per set of ranks: the transports share its state.
  LocalGroup(const LocalGroup&) = delete;
  LocalGroup& operator=(const LocalGroup&) = delete;

  // Runs f(rank's transport) on `size` threads and rethrows the first
  // exception any of them threw.
  static void run(int size, const std::function<void(Transport&)>& f);

  struct State;

 private:
  std::shared_ptr<State> m_state;
};

}  // namespace tetvr::comm
