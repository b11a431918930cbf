// One .vtu read by every rank (mesh/vtu_share.hpp): the shares, and cell
// data averaged onto points that several ranks' cells use.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <functional>
#include <limits>

#include "mesh/vtu_share.hpp"
#include "tetvr/mesh_share.hpp"

namespace tetvr::mesh {
namespace {

template <class T>
void append(std::vector<std::byte>& out, const T* v, size_t n) {
  const size_t at = out.size();
  out.resize(at + n * sizeof(T));
  std::memcpy(out.data() + at, v, n * sizeof(T));
}

// Which rank each received byte came from: `sizes` in rank order.
std::vector<int> sourcesOf(const std::vector<size_t>& sizes, size_t record) {
  std::vector<int> src;
  for (size_t r = 0; r < sizes.size(); ++r) src.insert(src.end(), sizes[r] / record, int(r));
  return src;
}

// Cell arrays (those whose name no point array takes) averaged onto the
// points, as tetrahedralize's cellToPoint does in one process: each point's
// sum runs over its cells' connectivity entries in file order, then is
// divided by their count. A point only this rank's cells use is summed
// here; a point on the border between ranks gets its entries, in file order
// (ranks hold consecutive cells), summed by the rank id mod P and sent back
// to the ranks that hold it. Returns each averaged array's components and
// the first cell whose value is not finite (the same on every rank).
struct Averaged {
  std::string name;
  int components = 1;
  uint64_t firstBad = std::numeric_limits<uint64_t>::max();
};
std::vector<Averaged> averageOntoPoints(VtuShare& s, Transport& t) {
  UnstructuredGrid& g = s.grid;
  const int P = t.size();
  std::vector<Averaged> out;
  std::vector<const DataArray*> arrays;
  for (const DataArray& a : g.cellData) {
    const bool taken = std::any_of(g.pointData.begin(), g.pointData.end(), [&](const DataArray& p) { return p.name == a.name; });
    if (!taken) out.push_back({a.name, a.components}), arrays.push_back(&a);
  }
  const size_t A = arrays.size(), np = g.pointCount(), nc = g.cellCount();
  if (!A) return out;
  // Each cell's value: the array's, or a vector's magnitude.
  std::vector<double> value(nc * A);
  for (size_t k = 0; k < A; ++k) {
    const DataArray& a = *arrays[k];
    const size_t m = size_t(a.components);
    for (size_t c = 0; c < nc; ++c) {
      double v = a.values[c * m];
      if (m > 1) {
        v = 0;
        for (size_t j = 0; j < m; ++j) v += a.values[c * m + j] * a.values[c * m + j];
        v = std::sqrt(v);
      }
      if (!std::isfinite(v)) {
        out[k].firstBad = std::min<uint64_t>(out[k].firstBad, s.firstCell + c);
        v = 0;  // (the error is raised for the rendered field only)
      }
      value[c * A + k] = v;
    }
  }
  std::vector<double> bad(A);
  for (size_t k = 0; k < A; ++k) bad[k] = double(out[k].firstBad);
  t.allreduceMin(bad);
  for (size_t k = 0; k < A; ++k) out[k].firstBad = bad[k] >= 1.8e19 ? std::numeric_limits<uint64_t>::max() : uint64_t(bad[k]);

  // 1. Which points other ranks' cells use too: their owners count the ranks.
  std::vector<std::vector<std::byte>> send(static_cast<size_t>(P));
  for (uint64_t id : s.ids) append(send[size_t(id % uint64_t(P))], &id, 1);
  std::vector<size_t> sizes;
  std::vector<std::byte> in = t.allToAll(send, &sizes);
  std::vector<int> from = sourcesOf(sizes, sizeof(uint64_t));
  struct Holder {
    uint64_t id;
    int rank;
  };
  std::vector<Holder> holders(from.size());
  for (size_t i = 0; i < from.size(); ++i) std::memcpy(&holders[i].id, in.data() + i * 8, 8), holders[i].rank = from[i];
  in = {};
  std::stable_sort(holders.begin(), holders.end(), [](const Holder& a, const Holder& b) { return a.id < b.id; });
  std::vector<Holder> shared;  // (id, rank) for ids held by two ranks or more
  for (size_t i = 0; i < holders.size();) {
    size_t j = i;
    while (j < holders.size() && holders[j].id == holders[i].id) ++j;
    if (j - i > 1) shared.insert(shared.end(), holders.begin() + ptrdiff_t(i), holders.begin() + ptrdiff_t(j));
    i = j;
  }
  holders = {};
  for (auto& b : send) b.clear();
  for (const Holder& h : shared) append(send[size_t(h.rank)], &h.id, 1);
  in = t.allToAll(send, &sizes);
  std::vector<uint8_t> border(np, 0);
  for (size_t i = 0; i < in.size() / 8; ++i) {
    uint64_t id;
    std::memcpy(&id, in.data() + i * 8, 8);
    border[size_t(std::lower_bound(s.ids.begin(), s.ids.end(), id) - s.ids.begin())] = 1;
  }
  in = {};

  // 2. Sums here for this rank's own points; the border points' entries,
  // in file order, to their owners.
  std::vector<double> sum(np * A, 0.0);
  std::vector<uint32_t> count(np, 0);
  for (auto& b : send) b.clear();
  for (size_t c = 0; c < nc; ++c)
    for (int64_t e = g.offsets[c]; e < g.offsets[c + 1]; ++e) {
      const size_t p = size_t(g.connectivity[size_t(e)]);
      if (border[p]) {
        auto& b = send[size_t(s.ids[p] % uint64_t(P))];
        append(b, &s.ids[p], 1);
        append(b, value.data() + c * A, A);
        continue;
      }
      for (size_t k = 0; k < A; ++k) sum[p * A + k] += value[c * A + k];
      ++count[p];
    }
  value = {};
  const size_t record = 8 + 8 * A;
  in = t.allToAll(send, &sizes);
  for (auto& b : send) b = {};
  // Received in rank order, so a stable sort by id keeps each point's
  // entries in file order.
  const size_t n = in.size() / record;
  std::vector<uint32_t> order(n);
  std::vector<uint64_t> idOf(n);
  for (size_t i = 0; i < n; ++i) order[i] = uint32_t(i), std::memcpy(&idOf[i], in.data() + i * record, 8);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return idOf[a] < idOf[b]; });
  std::vector<std::byte> mean;  // (id, A means) per border point owned here, in id order
  std::vector<double> acc(A);
  for (size_t i = 0; i < n;) {
    const uint64_t id = idOf[order[i]];
    std::fill(acc.begin(), acc.end(), 0.0);
    uint32_t k = 0;
    for (; i < n && idOf[order[i]] == id; ++i, ++k)
      for (size_t a = 0; a < A; ++a) {
        double v;
        std::memcpy(&v, in.data() + size_t(order[i]) * record + 8 + 8 * a, 8);
        acc[a] += v;
      }
    for (double& v : acc) v /= k;
    append(mean, &id, 1);
    append(mean, acc.data(), A);
  }
  in = {};
  // 3. Each border point's mean to the ranks that hold it.
  size_t at = 0;
  for (size_t i = 0; i < mean.size() / record; ++i) {
    uint64_t id;
    std::memcpy(&id, mean.data() + i * record, 8);
    while (at < shared.size() && shared[at].id < id) ++at;
    for (size_t j = at; j < shared.size() && shared[j].id == id; ++j)
      send[size_t(shared[j].rank)].insert(send[size_t(shared[j].rank)].end(), mean.begin() + ptrdiff_t(i * record),
                                          mean.begin() + ptrdiff_t((i + 1) * record));
  }
  mean = {}, shared = {};
  in = t.allToAll(send, &sizes);
  send.clear();
  for (size_t i = 0; i < in.size() / record; ++i) {
    uint64_t id;
    std::memcpy(&id, in.data() + i * record, 8);
    const size_t p = size_t(std::lower_bound(s.ids.begin(), s.ids.end(), id) - s.ids.begin());
    std::memcpy(sum.data() + p * A, in.data() + i * record + 8, 8 * A);
    count[p] = 1;
  }
  in = {};
  for (size_t k = 0; k < A; ++k) {
    DataArray d{arrays[k]->name, 1, std::vector<double>(np)};
    for (size_t p = 0; p < np; ++p) d.values[p] = count[p] ? sum[p * A + k] / count[p] : 0.0;
    g.pointData.push_back(std::move(d));
  }
  // The cell arrays are now point arrays of the same names.
  std::erase_if(g.cellData, [&](const DataArray& a) {
    return std::any_of(out.begin(), out.end(), [&](const Averaged& x) { return x.name == a.name; });
  });
  return out;
}

// Runs f on every rank. An input error that every rank with a share met
// alike (the header's, a field the file lacks) is reported as one process
// reports it; one that only some ranks met names the first of them (a
// corrupt block in its share), as allOrFail does. Other errors: allOrFail's.
void sharesOrFail(Transport& t, bool active, const std::function<void()>& f) {
  const int P = t.size();
  std::string mine;
  std::exception_ptr other;
  try {
    f();
  } catch (const InputError& e) {
    mine = *e.what() ? e.what() : "unknown error";
  } catch (...) {
    other = std::current_exception();
  }
  if (t.any(other != nullptr)) allOrFail(t, [&] {
      if (other) std::rethrow_exception(other);
    });
  double first = mine.empty() ? double(P) : double(t.rank());
  t.allreduceMin(std::span<double>(&first, 1));
  if (first >= P) return;
  const int who = int(first);
  const std::string msg = t.broadcastString(mine, who);
  const bool alike = !t.any(active && mine != msg);
  throw SharedInputError(alike || P == 1 ? msg : "rank " + std::to_string(who) + ": " + msg);
}

}  // namespace

void readSharedVtu(MeshShare& share, const std::string& path, const ReadOptions& options, Transport& t) {
  const int P = t.size(), me = t.rank();
  VtuShare s;
  sharesOrFail(t, true, [&] { s = readVtuShare(path, me, P); });
  if (s.cells == 0) throw SharedInputError(path + ": the mesh has no cells: nothing to render");
  UnstructuredGrid& g = s.grid;
  // The first rank with cells speaks for the field (ranks may outnumber cells).
  double who = g.cellCount() ? double(me) : double(P);
  t.allreduceMin(std::span<double>(&who, 1));
  const int owner = int(who);
  std::vector<Averaged> averaged;
  if (options.tetrahedralize.cellToPoint) averaged = averageOntoPoints(s, t);
  sharesOrFail(t, g.cellCount() > 0, [&] {
    if (g.cellCount()) share.mesh = tetrahedralize(g, options.tetrahedralize, &share.report);
  });
  // Every rank learns the field and how it was made.
  share.mesh.field = t.broadcastString(share.mesh.field, owner);
  double flags[3] = {share.report.fieldFromCells ? 1.0 : 0.0, share.report.cellToPoint ? 1.0 : 0.0,
                     share.report.fieldIsMagnitude ? 1.0 : 0.0};
  t.broadcast(std::span<double>(flags, 3), owner);
  share.report.field = share.mesh.field;
  share.report.fieldFromCells = flags[0] > 0, share.report.cellToPoint = flags[1] > 0;
  share.report.fieldIsMagnitude = flags[2] > 0;
  for (const Averaged& a : averaged)
    if (a.name == share.mesh.field) {
      share.report.fieldFromCells = share.report.cellToPoint = true;
      share.report.fieldIsMagnitude = a.components > 1;
      if (a.firstBad != std::numeric_limits<uint64_t>::max())
        throw SharedInputError(path + ": cell array '" + a.name + "' has a non-finite value at tuple " + std::to_string(a.firstBad));
    }
  share.pieces = g.cellCount() ? 1 : 0;
  if (g.cellCount()) share.globalIds = std::move(s.ids);
  share.order = NodeOrder::GlobalIds;
  share.distribution = Distribution::AsGiven;
  if (options.keepGrids && g.cellCount()) share.grids.push_back(std::move(g));
}

}  // namespace tetvr::mesh
