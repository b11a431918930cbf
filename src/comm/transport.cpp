// The typed helpers of Transport, the failure-sharing helpers and the
// one-rank transport.
#include "tetvr/transport.hpp"

#include <chrono>
#include <new>
#include <cstring>
#include <stdexcept>

#include "tetvr/types.hpp"

namespace tetvr {

std::vector<double> Transport::gather(std::span<const double> values, int root) {
  auto bytes = gatherBytes(std::as_bytes(values), root, nullptr);
  std::vector<double> out(bytes.size() / sizeof(double));
  if (!bytes.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

std::vector<float> Transport::gatherFloats(std::span<const float> local, int root) {
  auto bytes = gatherBytes(std::as_bytes(local), root, nullptr);
  std::vector<float> out(bytes.size() / sizeof(float));
  if (!bytes.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

std::string Transport::broadcastString(const std::string& s, int root) {
  double n = rank() == root ? double(s.size()) : 0.0;
  broadcast(std::span<double>(&n, 1), root);
  std::string out = rank() == root ? s : std::string(size_t(n), '\0');
  if (!out.empty()) broadcast(std::as_writable_bytes(std::span<char>(out.data(), out.size())), root);
  return out;
}

std::unique_ptr<Transport> Transport::duplicate() {
  throw std::logic_error("this transport cannot be duplicated for threads");
}

bool Transport::any(bool flag) {
  double v = flag ? 1.0 : 0.0;
  allreduceMax(std::span<double>(&v, 1));
  return v > 0;
}

namespace {
// An error shared with every rank keeps its kind: the first character of
// the shared text says which (I input, O I/O, M memory).
std::string kindOf(const std::exception& e, const std::string& what) {
  if (dynamic_cast<const IoError*>(&e)) return "O" + what;
  if (dynamic_cast<const std::bad_alloc*>(&e)) return "Mout of memory";
  if (dynamic_cast<const MemoryError*>(&e)) return "M" + what;
  return "I" + what;
}
[[noreturn]] void rethrowShared(const std::string& shared, const std::string& prefix) {
  const std::string msg = prefix + shared.substr(1);
  if (shared[0] == 'O') throw SharedIoError(msg);
  if (shared[0] == 'M') throw SharedMemoryError(msg);
  throw SharedInputError(msg);
}
}  // namespace

void rootOrFail(Transport& t, const std::function<void()>& f) {
  std::string error;
  if (t.rank() == 0) {
    try {
      f();
    } catch (const std::exception& e) {
      error = kindOf(e, *e.what() ? e.what() : "unknown error");
    }
  }
  error = t.broadcastString(error, 0);
  if (!error.empty()) rethrowShared(error, "");
}

void allOrFail(Transport& t, const std::function<void()>& f) {
  std::string error;
  bool failed = false;
  try {
    f();
  } catch (const std::exception& e) {
    error = kindOf(e, *e.what() ? e.what() : "unknown error");
    failed = true;
  }
  const int P = t.size();
  double first = failed ? double(t.rank()) : double(P);
  t.allreduceMin(std::span<double>(&first, 1));
  if (first >= P) return;
  const int who = int(first);
  std::string shared = t.broadcastString(error, who);
  const std::string prefix = "rank " + std::to_string(who) + ": ";
  rethrowShared(shared, P > 1 && shared.compare(1, prefix.size(), prefix) != 0 ? prefix : "");
}

// --- SerialTransport ----------------------------------------------------------

double SerialTransport::wtime() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
std::vector<std::byte> SerialTransport::gatherBytes(std::span<const std::byte> local, int, std::vector<size_t>* sizes) {
  if (sizes) *sizes = {local.size()};
  return {local.begin(), local.end()};
}
std::vector<std::byte> SerialTransport::allToAll(const std::vector<std::vector<std::byte>>& out,
                                                 std::vector<size_t>* sizes) {
  if (out.size() != 1) throw std::logic_error("allToAll: one buffer per rank expected");
  if (sizes) *sizes = {out[0].size()};
  return out[0];
}
void SerialTransport::issend(Request&, const void*, size_t, int, int) {
  throw std::logic_error("SerialTransport: no other rank to send to");
}
void SerialTransport::irecv(Request& r, void*, size_t, int) { r = {1, true}; }  // never matched
bool SerialTransport::test(Request& r, size_t* bytes) {
  if (bytes) *bytes = 0;
  if (r.handle == 0 && r.active) {  // a barrier of one completes at once; a receive never does
    r.active = false;
    return true;
  }
  return !r.active;
}
bool SerialTransport::cancelReceive(Request& r, size_t*) {
  r.active = false;
  return false;
}
void SerialTransport::send(const void*, size_t, int, int) {
  throw std::logic_error("SerialTransport: no other rank to send to");
}
void SerialTransport::recv(void*, size_t, int, int) {
  throw std::logic_error("SerialTransport: no other rank to receive from");
}

}  // namespace tetvr
