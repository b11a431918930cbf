#include "comm/communicator.hpp"

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <functional>

#include "comm/mpi_check.hpp"
#include "partition/round_robin.hpp"

namespace tetvr::comm {

MpiSession::MpiSession(int* argc, char*** argv) {
  int done = 0;
  MPI_Initialized(&done);
  if (!done) checkMpi(MPI_Init(argc, argv), "MPI_Init");
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
}
MpiSession::~MpiSession() {
  int fin = 0;
  MPI_Finalized(&fin);
  if (!fin) MPI_Finalize();
}
std::string mpiLibraryVersion() {
  char v[MPI_MAX_LIBRARY_VERSION_STRING];
  int n = 0;
  MPI_Get_library_version(v, &n);
  std::string s(v, size_t(n));
  auto nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

Communicator::Communicator() {
  checkMpi(MPI_Comm_rank(MPI_COMM_WORLD, &m_rank), "MPI_Comm_rank");
  checkMpi(MPI_Comm_size(MPI_COMM_WORLD, &m_size), "MPI_Comm_size");
}
void Communicator::allreduceSum(std::span<double> v) {
  checkMpi(MPI_Allreduce(MPI_IN_PLACE, v.data(), int(v.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce");
}
void Communicator::allreduceMin(std::span<double> v) {
  checkMpi(MPI_Allreduce(MPI_IN_PLACE, v.data(), int(v.size()), MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
}
void Communicator::allreduceMax(std::span<double> v) {
  checkMpi(MPI_Allreduce(MPI_IN_PLACE, v.data(), int(v.size()), MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
}
void Communicator::allreduceSumU64(std::span<uint64_t> v) {
  checkMpi(MPI_Allreduce(MPI_IN_PLACE, v.data(), int(v.size()), MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce");
}
void Communicator::allreduceMaxU64(std::span<uint64_t> v) {
  checkMpi(MPI_Allreduce(MPI_IN_PLACE, v.data(), int(v.size()), MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
}
std::vector<double> Communicator::gather(std::span<const double> v, int root) {
  std::vector<double> all(m_rank == root ? v.size() * size_t(m_size) : 0);
  checkMpi(MPI_Gather(v.data(), int(v.size()), MPI_DOUBLE, all.data(), int(v.size()), MPI_DOUBLE, root, MPI_COMM_WORLD),
           "MPI_Gather");
  return all;
}
void Communicator::broadcast(std::span<double> v, int root) {
  checkMpi(MPI_Bcast(v.data(), int(v.size()), MPI_DOUBLE, root, MPI_COMM_WORLD), "MPI_Bcast");
}
void Communicator::barrier() { checkMpi(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier"); }
double Communicator::wtime() const { return MPI_Wtime(); }

std::string Communicator::broadcastString(const std::string& s, int root) {
  uint64_t n = s.size();
  checkMpi(MPI_Bcast(&n, 1, MPI_UINT64_T, root, MPI_COMM_WORLD), "MPI_Bcast");
  std::string out = m_rank == root ? s : std::string(n, '\0');
  if (n) checkMpi(MPI_Bcast(out.data(), int(n), MPI_CHAR, root, MPI_COMM_WORLD), "MPI_Bcast");
  return out;
}

std::vector<float> Communicator::gatherFloats(const std::vector<float>& local, int root, std::vector<int>* countsOut) {
  if (local.size() > size_t(INT32_MAX)) throw std::runtime_error("image part too large to gather (over 2^31 floats)");
  int n = int(local.size());
  std::vector<int> counts(static_cast<size_t>(m_size)), displs(static_cast<size_t>(m_size));
  checkMpi(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, root, MPI_COMM_WORLD), "MPI_Gather");
  std::vector<float> all;
  if (m_rank == root) {
    size_t total = 0;
    for (int r = 0; r < m_size; ++r) displs[size_t(r)] = int(total), total += size_t(counts[size_t(r)]);
    all.resize(total);
  }
  checkMpi(MPI_Gatherv(local.data(), n, MPI_FLOAT, all.data(), counts.data(), displs.data(), MPI_FLOAT, root,
                       MPI_COMM_WORLD),
           "MPI_Gatherv");
  if (countsOut) *countsOut = counts;
  return all;
}

void rootOrFail(Communicator& comm, const std::function<void()>& f) {
  std::string error;
  if (comm.rank() == 0) {
    try {
      f();
    } catch (const std::exception& e) {
      error = e.what();
      if (error.empty()) error = "unknown error";
    }
  }
  error = comm.broadcastString(error, 0);
  if (!error.empty()) throw InputError(error);
}

namespace {
// Point-to-point transfers of any size: MPI counts are ints, so send in pieces.
constexpr size_t kChunk = size_t(1) << 30;
void sendBytes(const void* data, size_t n, int dest, int tag) {
  const char* p = static_cast<const char*>(data);
  for (size_t off = 0; off < n || off == 0; off += kChunk) {
    int len = int(std::min(kChunk, n - off));
    checkMpi(MPI_Send(p + off, len, MPI_BYTE, dest, tag, MPI_COMM_WORLD), "MPI_Send");
    if (n == 0) break;
  }
}
void recvBytes(void* data, size_t n, int src, int tag) {
  char* p = static_cast<char*>(data);
  for (size_t off = 0; off < n || off == 0; off += kChunk) {
    int len = int(std::min(kChunk, n - off));
    checkMpi(MPI_Recv(p + off, len, MPI_BYTE, src, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    if (n == 0) break;
  }
}
}  // namespace

TetMesh distributeMesh(TetMesh* global, Communicator& comm, DistributionReport* report) {
  const int P = comm.size(), me = comm.rank();
  constexpr int kNodeTag = 21, kCellTag = 22;
  double t0 = MPI_Wtime();
  DistributionReport rep;
  TetMesh local;
  double range[2] = {0, 0};
  std::string field;
  if (me == 0) {
    range[0] = global->scalarMin, range[1] = global->scalarMax;
    field = global->field;
    for (int r = 1; r < P; ++r) {
      TetMesh part = partition::extractRoundRobin(*global, r, P);
      uint64_t counts[2] = {part.nodes.size(), part.cells.size()};
      checkMpi(MPI_Send(counts, 2, MPI_UINT64_T, r, kNodeTag, MPI_COMM_WORLD), "MPI_Send");
      sendBytes(part.nodes.data(), part.nodes.size() * sizeof(Node), r, kNodeTag);
      sendBytes(part.cells.data(), part.cells.size() * sizeof(Cell), r, kCellTag);
      rep.bytesSentTotal += counts[0] * sizeof(Node) + counts[1] * sizeof(Cell);
    }
    local = partition::extractRoundRobin(*global, 0, P);
    *global = TetMesh{};  // the reader frees the whole mesh: memory per rank scales as 1/P
    rep.bytesReceived = local.nodes.size() * sizeof(Node) + local.cells.size() * sizeof(Cell);
  } else {
    uint64_t counts[2];
    checkMpi(MPI_Recv(counts, 2, MPI_UINT64_T, 0, kNodeTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    local.nodes.resize(counts[0]);
    local.cells.resize(counts[1]);
    recvBytes(local.nodes.data(), counts[0] * sizeof(Node), 0, kNodeTag);
    recvBytes(local.cells.data(), counts[1] * sizeof(Cell), 0, kCellTag);
    rep.bytesReceived = counts[0] * sizeof(Node) + counts[1] * sizeof(Cell);
  }
  comm.broadcast(range, 0);
  local.scalarMin = range[0], local.scalarMax = range[1];
  local.field = comm.broadcastString(field, 0);
  rep.seconds = MPI_Wtime() - t0;
  if (report) *report = rep;
  return local;
}

}  // namespace tetvr::comm
