// The MPI communicator behind the Collective interface. This header does not
// include <mpi.h>: only the .cpp files of comm/ do. Every MPI call is checked
// and throws with the call's name and MPI_Error_string.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "tetvr/collective.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr::comm {

// MPI_Init / MPI_Finalize for a program's lifetime.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};
std::string mpiLibraryVersion();

class Communicator final : public Collective {
 public:
  Communicator();  // MPI_COMM_WORLD
  int rank() const override { return m_rank; }
  int size() const override { return m_size; }
  void allreduceSum(std::span<double> v) override;
  void allreduceMin(std::span<double> v) override;
  void allreduceMax(std::span<double> v) override;
  std::vector<double> gather(std::span<const double> values, int root) override;
  void broadcast(std::span<double> v, int root) override;
  void barrier() override;
  void allreduceSumU64(std::span<uint64_t> v);
  void allreduceMaxU64(std::span<uint64_t> v);
  // Broadcasts a string from root (error messages, names).
  std::string broadcastString(const std::string& s, int root);
  // Gathers variable-length float arrays to root (rank order, concatenated).
  std::vector<float> gatherFloats(const std::vector<float>& local, int root, std::vector<int>* counts = nullptr);
  double wtime() const;

 private:
  int m_rank = 0, m_size = 1;
};

// Round-robin distribution (section 3 of the paper): cell i goes to rank
// i mod P with only the nodes it uses, re-indexed locally in increasing
// global id (so the canonical vertex order is the same on every rank).
// Rank 0 passes the whole mesh and frees it; the others pass nothing.
struct DistributionReport {
  uint64_t bytesReceived = 0;   // this rank's share
  uint64_t bytesSentTotal = 0;  // on rank 0: everything it sent
  double seconds = 0;
};
TetMesh distributeMesh(TetMesh* global, Communicator& comm, DistributionReport* report = nullptr);

// Runs `f` on rank 0 and broadcasts its outcome: if it threw, every rank throws
// an InputError with the same message (so all ranks exit cleanly, not hang).
void rootOrFail(Communicator& comm, const std::function<void()>& f);

}  // namespace tetvr::comm
