// The checks shared by the one-process and the collective readers of pieces.
#include "mesh/pvtu_piece.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace tetvr::mesh {
namespace {

std::string number(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

Piece pieceOf(UnstructuredGrid grid, const std::string& idName) {
  Piece p;
  p.grid = std::move(grid);
  // Counts, indices and array lengths before anything indexes by them (the
  // ids among them: one per point).
  p.grid.validate();
  // Connectivity past the last cell's end belongs to no cell: dropped (it
  // is not checked, and later passes remap every entry).
  if (p.grid.connectivity.size() > size_t(p.grid.offsets.back())) p.grid.connectivity.resize(size_t(p.grid.offsets.back()));
  auto& pd = p.grid.pointData;
  auto it = std::find_if(pd.begin(), pd.end(), [&](const DataArray& a) { return a.name == idName; });
  if (it == pd.end()) return p;
  if (it->components != 1)
    throw InputError(p.grid.source + ": global point ids '" + idName + "' have " + std::to_string(it->components) +
                     " components, expected 1");
  p.hasIds = true;
  p.ids.reserve(it->values.size());
  for (size_t i = 0; i < it->values.size(); ++i) {
    const double v = it->values[i];
    // (NaN fails the first test.)
    if (!(v >= 0 && v < 9007199254740992.0) || v != std::floor(v))
      throw InputError(p.grid.source + ": point " + std::to_string(i) + " has global id " + number(v) +
                       ": expected a whole number in [0, 2^53)");
    p.ids.push_back(uint64_t(v));
  }
  pd.erase(it);
  return p;
}

Piece readPvtuPiece(const PvtuIndex& idx, size_t k, const std::string& pvtu) {
  Piece p = pieceOf(readVtu(idx.pieces[k]), idx.globalIds.empty() ? "GlobalNodeIds" : idx.globalIds);
  if (p.empty()) return p;
  const UnstructuredGrid& g = p.grid;
  auto check = [&](const std::vector<DataArray>& set, const std::vector<std::string>& names, const std::vector<int>& comps,
                   const char* kind) {
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] == idx.globalIds && set.data() == g.pointData.data()) {
        if (!p.hasIds) throw InputError(g.source + ": lacks the global point ids '" + names[i] + "' that " + pvtu + " declares");
        continue;
      }
      auto it = std::find_if(set.begin(), set.end(), [&](const DataArray& a) { return a.name == names[i]; });
      if (it == set.end())
        throw InputError(g.source + ": lacks " + kind + " array '" + names[i] + "' that " + pvtu + " declares");
      const int want = i < comps.size() ? comps[i] : 1;
      if (it->components != want)
        throw InputError(g.source + ": " + kind + " array '" + names[i] + "' has " + std::to_string(it->components) +
                         " components, " + pvtu + " declares " + std::to_string(want));
    }
  };
  check(g.pointData, idx.pointArrays, idx.pointComponents, "point");
  check(g.cellData, idx.cellArrays, idx.cellComponents, "cell");
  return p;
}

std::string arraySignature(const UnstructuredGrid& g) {
  std::vector<std::string> items;
  for (auto& a : g.pointData) items.push_back("p:" + a.name + '\x1f' + std::to_string(a.components));
  for (auto& a : g.cellData) items.push_back("c:" + a.name + '\x1f' + std::to_string(a.components));
  std::sort(items.begin(), items.end());
  std::string s;
  for (auto& i : items) s += i + '\x1e';
  return s;
}

void checkSameArrays(const std::string& sigA, const std::string& sourceA, const std::string& sigB,
                     const std::string& sourceB) {
  if (sigA == sigB) return;
  struct Entry {
    std::string kind, name;
    int components;
  };
  auto parse = [](const std::string& s) {
    std::vector<Entry> out;
    for (size_t a = 0, b; (b = s.find('\x1e', a)) != std::string::npos; a = b + 1) {
      const std::string item = s.substr(a, b - a);
      const size_t u = item.find('\x1f');
      out.push_back({item.substr(0, 1) == "p" ? "point" : "cell", item.substr(2, u - 2), std::atoi(item.c_str() + u + 1)});
    }
    return out;
  };
  const auto a = parse(sigA), b = parse(sigB);
  for (const Entry& x : a) {
    auto it = std::find_if(b.begin(), b.end(), [&](const Entry& y) { return y.kind == x.kind && y.name == x.name; });
    if (it == b.end())
      throw InputError(sourceB + ": lacks " + x.kind + " array '" + x.name + "' that " + sourceA + " has");
    if (it->components != x.components)
      throw InputError(x.kind + " array '" + x.name + "' has " + std::to_string(x.components) + " components in " +
                       sourceA + ", " + std::to_string(it->components) + " in " + sourceB);
  }
  for (const Entry& y : b)
    if (std::none_of(a.begin(), a.end(), [&](const Entry& x) { return y.kind == x.kind && y.name == x.name; }))
      throw InputError(sourceB + ": has " + y.kind + " array '" + y.name + "' that " + sourceA + " lacks");
  throw InputError(sourceB + ": its arrays differ from " + sourceA + "'s");
}

IdRecord idRecord(const Piece& p, size_t i, uint32_t piece) {
  uint64_t h = 0x9e3779b97f4a7c15ull;
  for (int c = 0; c < 3; ++c) {
    double v = p.grid.points[3 * i + size_t(c)];
    if (v == 0) v = 0;  // -0 and 0 coincide
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    // splitmix64 over the running digest and the coordinate's bits
    uint64_t z = (h ^ bits) + 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    h = z ^ (z >> 31);
  }
  return {p.ids[i], h, piece, uint32_t(i)};
}

void checkGlobalIds(std::vector<IdRecord>& r, const std::function<std::string(uint64_t)>& pieceName) {
  std::sort(r.begin(), r.end(), [](const IdRecord& a, const IdRecord& b) {
    return a.id != b.id ? a.id < b.id : a.piece != b.piece ? a.piece < b.piece : a.point < b.point;
  });
  for (size_t i = 1; i < r.size(); ++i) {
    const IdRecord &a = r[i - 1], &b = r[i];
    if (a.id == b.id && a.where != b.where)
      throw InputError(pieceName(b.piece) + ": point " + std::to_string(b.point) + " has global id " + std::to_string(b.id) +
                       ", as has point " + std::to_string(a.point) + " of " + pieceName(a.piece) +
                       ", at other coordinates: equal global ids must name coinciding points");
  }
}

std::string defaultField(const PvtuIndex* idx, const UnstructuredGrid* g) {
  if (idx) {
    for (auto& n : idx->pointArrays)
      if (n != idx->globalIds && n != "GlobalNodeIds") return n;
    if (!idx->cellArrays.empty()) return idx->cellArrays.front();
  }
  if (g) {
    if (!g->pointData.empty()) return g->pointData.front().name;
    if (!g->cellData.empty()) return g->cellData.front().name;
  }
  return "";
}

}  // namespace tetvr::mesh
