// The Transport over a duplicate of the caller's MPI communicator. Every MPI
// call is checked and throws with the call's name and MPI_Error_string.
#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cstring>
#include <stdexcept>

#include "comm/mpi_check.hpp"
#include "tetvr/mpi.hpp"

namespace tetvr {
namespace {

static_assert(sizeof(MPI_Request) <= sizeof(uint64_t), "an MPI_Request must fit a Request handle");

MPI_Request toMpi(const Request& r) {
  if (!r.active) return MPI_REQUEST_NULL;
  MPI_Request q;
  std::memcpy(&q, &r.handle, sizeof q);
  return q;
}
void fromMpi(Request& r, MPI_Request q) {
  r.active = q != MPI_REQUEST_NULL;
  r.handle = 0;
  if (r.active) std::memcpy(&r.handle, &q, sizeof q);
}
MPI_Op toMpi(ReduceOp op) { return op == ReduceOp::Sum ? MPI_SUM : op == ReduceOp::Min ? MPI_MIN : MPI_MAX; }
int toCount(size_t n, const char* what) {
  if (n > size_t(INT_MAX)) throw std::runtime_error(std::string(what) + ": more than 2^31 elements in one call");
  return int(n);
}

// Transfers of any size: MPI counts are ints, so large ones go in pieces.
constexpr size_t kChunk = size_t(1) << 30;

class MpiTransport final : public Transport {
 public:
  explicit MpiTransport(MPI_Comm comm) {
    int init = 0;
    MPI_Initialized(&init);
    if (!init) throw std::runtime_error("tetvr::makeMpiTransport: MPI is not initialised (call MPI_Init first)");
    if (comm == MPI_COMM_NULL) throw std::invalid_argument("tetvr::makeMpiTransport: MPI_COMM_NULL");
    comm::checkMpi(MPI_Comm_dup(comm, &m_comm), "MPI_Comm_dup");
    comm::checkMpi(MPI_Comm_set_errhandler(m_comm, MPI_ERRORS_RETURN), "MPI_Comm_set_errhandler");
    comm::checkMpi(MPI_Comm_rank(m_comm, &m_rank), "MPI_Comm_rank");
    comm::checkMpi(MPI_Comm_size(m_comm, &m_size), "MPI_Comm_size");
  }
  ~MpiTransport() override {
    int fin = 0;
    MPI_Finalized(&fin);
    if (!fin) MPI_Comm_free(&m_comm);
  }
  int rank() const override { return m_rank; }
  int size() const override { return m_size; }
  double wtime() const override { return MPI_Wtime(); }

  // Threads use their duplicates at once only where the library allows any
  // thread to call at any time (MPI_THREAD_MULTIPLE).
  bool concurrent() const override {
    int level = MPI_THREAD_SINGLE;
    MPI_Query_thread(&level);
    return level == MPI_THREAD_MULTIPLE;
  }
  std::unique_ptr<Transport> duplicate() override { return std::make_unique<MpiTransport>(m_comm); }

  void allreduce(std::span<double> v, ReduceOp op) override {
    comm::checkMpi(MPI_Allreduce(MPI_IN_PLACE, v.data(), toCount(v.size(), "MPI_Allreduce"), MPI_DOUBLE, toMpi(op), m_comm),
                   "MPI_Allreduce");
  }
  void allreduce(std::span<uint64_t> v, ReduceOp op) override {
    comm::checkMpi(
        MPI_Allreduce(MPI_IN_PLACE, v.data(), toCount(v.size(), "MPI_Allreduce"), MPI_UINT64_T, toMpi(op), m_comm),
        "MPI_Allreduce");
  }
  void broadcast(std::span<std::byte> data, int root) override {
    for (size_t off = 0; off < data.size(); off += kChunk)
      comm::checkMpi(MPI_Bcast(data.data() + off, int(std::min(kChunk, data.size() - off)), MPI_BYTE, root, m_comm),
                     "MPI_Bcast");
  }
  std::vector<std::byte> gatherBytes(std::span<const std::byte> local, int root, std::vector<size_t>* sizes) override {
    int n = toCount(local.size(), "MPI_Gatherv");
    std::vector<int> counts(static_cast<size_t>(m_size)), displs(static_cast<size_t>(m_size));
    comm::checkMpi(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, root, m_comm), "MPI_Gather");
    std::vector<std::byte> all;
    if (m_rank == root) {
      size_t total = 0;
      for (int r = 0; r < m_size; ++r) displs[size_t(r)] = toCount(total, "MPI_Gatherv"), total += size_t(counts[size_t(r)]);
      toCount(total, "MPI_Gatherv");
      all.resize(total);
      if (sizes) sizes->assign(counts.begin(), counts.end());
    }
    comm::checkMpi(MPI_Gatherv(local.data(), n, MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE, root, m_comm),
                   "MPI_Gatherv");
    return all;
  }
  std::vector<std::byte> allToAll(const std::vector<std::vector<std::byte>>& out, std::vector<size_t>* sizes) override {
    if (out.size() != size_t(m_size)) throw std::logic_error("allToAll: one buffer per rank expected");
    std::vector<uint64_t> sendN(static_cast<size_t>(m_size)), recvN(static_cast<size_t>(m_size));
    for (int d = 0; d < m_size; ++d) sendN[size_t(d)] = out[size_t(d)].size();
    comm::checkMpi(MPI_Alltoall(sendN.data(), 1, MPI_UINT64_T, recvN.data(), 1, MPI_UINT64_T, m_comm), "MPI_Alltoall");
    size_t total = 0;
    std::vector<size_t> at(static_cast<size_t>(m_size));
    for (int s = 0; s < m_size; ++s) at[size_t(s)] = total, total += recvN[size_t(s)];
    std::vector<std::byte> in(total);
    // Point to point in pieces (any size), all posted at once: no ordering deadlock.
    std::vector<MPI_Request> reqs;
    constexpr int kTag = 7;
    for (int s = 0; s < m_size; ++s)
      for (size_t off = 0; off < recvN[size_t(s)]; off += kChunk) {
        reqs.emplace_back();
        comm::checkMpi(MPI_Irecv(in.data() + at[size_t(s)] + off, int(std::min(kChunk, recvN[size_t(s)] - off)), MPI_BYTE,
                                 s, kTag, m_comm, &reqs.back()),
                       "MPI_Irecv");
      }
    for (int d = 0; d < m_size; ++d)
      for (size_t off = 0; off < sendN[size_t(d)]; off += kChunk) {
        reqs.emplace_back();
        comm::checkMpi(MPI_Isend(out[size_t(d)].data() + off, int(std::min(kChunk, sendN[size_t(d)] - off)), MPI_BYTE, d,
                                 kTag, m_comm, &reqs.back()),
                       "MPI_Isend");
      }
    comm::checkMpi(MPI_Waitall(int(reqs.size()), reqs.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
    if (sizes) sizes->assign(recvN.begin(), recvN.end());
    return in;
  }
  void barrier() override { comm::checkMpi(MPI_Barrier(m_comm), "MPI_Barrier"); }

  void issend(Request& r, const void* data, size_t bytes, int dest, int tag) override {
    MPI_Request q;
    comm::checkMpi(MPI_Issend(data, toCount(bytes, "MPI_Issend"), MPI_BYTE, dest, tag, m_comm, &q), "MPI_Issend");
    fromMpi(r, q);
  }
  void irecv(Request& r, void* data, size_t capacity, int tag) override {
    MPI_Request q;
    comm::checkMpi(MPI_Irecv(data, toCount(capacity, "MPI_Irecv"), MPI_BYTE, MPI_ANY_SOURCE, tag, m_comm, &q),
                   "MPI_Irecv");
    fromMpi(r, q);
  }
  void ibarrier(Request& r) override {
    MPI_Request q;
    comm::checkMpi(MPI_Ibarrier(m_comm, &q), "MPI_Ibarrier");
    fromMpi(r, q);
  }
  bool test(Request& r, size_t* bytes) override {
    if (bytes) *bytes = 0;
    if (!r.active) return true;
    MPI_Request q = toMpi(r);
    MPI_Status st;
    int done = 0;
    comm::checkMpi(MPI_Test(&q, &done, &st), "MPI_Test");
    if (!done) return false;
    if (bytes) *bytes = countOf(st);
    fromMpi(r, q);
    r.active = false;
    return true;
  }
  int testSome(std::span<Request> reqs, std::vector<int>& indices, std::vector<size_t>& bytes) override {
    m_reqs.resize(reqs.size());
    m_idx.resize(reqs.size());
    m_st.resize(reqs.size());
    for (size_t i = 0; i < reqs.size(); ++i) m_reqs[i] = toMpi(reqs[i]);
    int count = 0;
    comm::checkMpi(MPI_Testsome(int(m_reqs.size()), m_reqs.data(), &count, m_idx.data(), m_st.data()), "MPI_Testsome");
    if (count == MPI_UNDEFINED || count <= 0) return 0;  // MPI_UNDEFINED: nothing active
    for (int k = 0; k < count; ++k) {
      const int i = m_idx[size_t(k)];
      reqs[size_t(i)].active = false;
      indices.push_back(i);
      bytes.push_back(countOf(m_st[size_t(k)]));
    }
    return count;
  }
  bool cancelReceive(Request& r, size_t* bytes) override {
    if (bytes) *bytes = 0;
    if (!r.active) return false;
    MPI_Request q = toMpi(r);
    comm::checkMpi(MPI_Cancel(&q), "MPI_Cancel");
    MPI_Status st;
    comm::checkMpi(MPI_Wait(&q, &st), "MPI_Wait");
    r.active = false;
    int cancelled = 0;
    MPI_Test_cancelled(&st, &cancelled);
    if (cancelled) return false;
    if (bytes) *bytes = countOf(st);
    return true;
  }
  void send(const void* data, size_t n, int dest, int tag) override {
    const char* p = static_cast<const char*>(data);
    size_t off = 0;
    do {
      comm::checkMpi(MPI_Send(p + off, int(std::min(kChunk, n - off)), MPI_BYTE, dest, tag, m_comm), "MPI_Send");
      off += kChunk;
    } while (off < n);
  }
  void recv(void* data, size_t n, int source, int tag) override {
    char* p = static_cast<char*>(data);
    size_t off = 0;
    do {
      comm::checkMpi(MPI_Recv(p + off, int(std::min(kChunk, n - off)), MPI_BYTE, source, tag, m_comm, MPI_STATUS_IGNORE),
                     "MPI_Recv");
      off += kChunk;
    } while (off < n);
  }

 private:
  static size_t countOf(const MPI_Status& st) {
    int n = 0;
    MPI_Get_count(&st, MPI_BYTE, &n);
    return n > 0 ? size_t(n) : 0;
  }
  MPI_Comm m_comm = MPI_COMM_NULL;
  int m_rank = 0, m_size = 1;
  std::vector<MPI_Request> m_reqs;
  std::vector<int> m_idx;
  std::vector<MPI_Status> m_st;
};

}  // namespace

std::unique_ptr<Transport> makeMpiTransport(MPI_Comm comm) { return std::make_unique<MpiTransport>(comm); }

std::string mpiLibraryVersion() {
  char v[MPI_MAX_LIBRARY_VERSION_STRING];
  int n = 0;
  MPI_Get_library_version(v, &n);
  std::string s(v, size_t(n));
  auto nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

}  // namespace tetvr
