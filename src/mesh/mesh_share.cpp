// Collective reading: plain files on rank 0, pieces spread over the ranks.
#include "tetvr/mesh_share.hpp"

#include <algorithm>
#include <array>

namespace tetvr {

MeshPart MeshShare::part() const {
  MeshPart p = viewAsPart(mesh);
  if (!globalIds.empty()) p.globalNodeIds = ArrayView::of<uint64_t>(globalIds);
  p.order = order;
  p.source = path;
  return p;
}

TetMesh MeshShare::field(const TetrahedralizeOptions& options) const {
  TetMesh out;
  for (const UnstructuredGrid& g : grids) appendMesh(out, tetrahedralize(g, options));
  return out;
}

namespace {

bool endsWith(const std::string& s, const char* suffix) {
  const std::string x(suffix);
  return s.size() >= x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0;
}

// Puts a piece's points in canonical order (by global id, or by exact
// coordinates), so that the quadrilateral faces of hexahedra, wedges and
// pyramids are split along the same diagonal by the pieces on both sides.
void canonicalPointOrder(UnstructuredGrid& g, std::vector<uint64_t>* ids) {
  const size_t np = g.pointCount();
  std::vector<uint32_t> perm(np);
  for (size_t i = 0; i < np; ++i) perm[i] = uint32_t(i);
  if (ids) {
    std::stable_sort(perm.begin(), perm.end(), [&](uint32_t a, uint32_t b) { return (*ids)[a] < (*ids)[b]; });
  } else {
    auto key = [&](uint32_t i) {
      return std::array<float, 3>{float(g.points[3 * i]), float(g.points[3 * i + 1]), float(g.points[3 * i + 2])};
    };
    std::stable_sort(perm.begin(), perm.end(), [&](uint32_t a, uint32_t b) { return key(a) < key(b); });
  }
  std::vector<int64_t> where(np);
  for (size_t i = 0; i < np; ++i) where[perm[i]] = int64_t(i);
  std::vector<double> pts(g.points.size());
  for (size_t i = 0; i < np; ++i)
    for (int c = 0; c < 3; ++c) pts[3 * i + size_t(c)] = g.points[3 * perm[i] + size_t(c)];
  g.points = std::move(pts);
  for (auto& v : g.connectivity) v = where[size_t(v)];
  for (auto& a : g.pointData) {
    std::vector<double> vals(a.values.size());
    const size_t k = size_t(a.components);
    for (size_t i = 0; i < np; ++i)
      for (size_t c = 0; c < k; ++c) vals[i * k + c] = a.values[perm[i] * k + c];
    a.values = std::move(vals);
  }
  if (ids) {
    std::vector<uint64_t> v(np);
    for (size_t i = 0; i < np; ++i) v[i] = (*ids)[perm[i]];
    *ids = std::move(v);
  }
}

// Every point array of a piece as the .pvtu declares them.
void checkArrays(const UnstructuredGrid& g, const PvtuIndex& idx, const std::string& pvtu) {
  auto has = [](const std::vector<DataArray>& set, const std::string& n) {
    return std::any_of(set.begin(), set.end(), [&](const DataArray& a) { return a.name == n; });
  };
  for (auto& n : idx.pointArrays)
    if (!has(g.pointData, n)) throw InputError(g.source + ": lacks point array '" + n + "' that " + pvtu + " declares");
  for (auto& n : idx.cellArrays)
    if (!has(g.cellData, n)) throw InputError(g.source + ": lacks cell array '" + n + "' that " + pvtu + " declares");
}

// Reads this rank's pieces of a .pvtu or a multi-piece .vtu.
void readPieces(MeshShare& share, const std::string& path, const ReadOptions& options, Transport& t) {
  const int P = t.size(), me = t.rank();
  PvtuIndex idx;
  int total = 0;
  const bool pvtu = endsWith(path, ".pvtu");
  rootOrFail(t, [&] {
    if (pvtu) {
      idx = readPvtuIndex(path);
      total = int(idx.pieces.size());
    } else {
      readVtuPieces(path, 0, 0, &total);  // (counts the pieces)
    }
  });
  double n = double(total);
  t.broadcast(std::span<double>(&n, 1), 0);
  total = int(n);
  if (pvtu) {
    std::string packed;
    if (me == 0)
      for (auto& s : idx.pieces) packed += s + '\n';
    packed = t.broadcastString(packed, 0);
    idx.pieces.clear();
    for (size_t a = 0, b; (b = packed.find('\n', a)) != std::string::npos; a = b + 1) idx.pieces.push_back(packed.substr(a, b - a));
    idx.globalIds = t.broadcastString(idx.globalIds, 0);
    std::string arrays;
    for (auto& x : idx.pointArrays) arrays += "p" + x + '\n';
    for (auto& x : idx.cellArrays) arrays += "c" + x + '\n';
    arrays = t.broadcastString(arrays, 0);
    idx.pointArrays.clear();
    idx.cellArrays.clear();
    for (size_t a = 0, b; (b = arrays.find('\n', a)) != std::string::npos; a = b + 1)
      (arrays[a] == 'p' ? idx.pointArrays : idx.cellArrays).push_back(arrays.substr(a + 1, b - a - 1));
  }
  // Contiguous runs of pieces: rank r reads [r N / P, (r + 1) N / P).
  const int first = int(int64_t(total) * me / P), last = int(int64_t(total) * (me + 1) / P);
  share.pieces = size_t(last - first);
  allOrFail(t, [&] {
    std::vector<UnstructuredGrid> grids;
    if (pvtu) {
      for (int i = first; i < last; ++i) {
        grids.push_back(readVtu(idx.pieces[size_t(i)]));
        checkArrays(grids.back(), idx, path);
      }
    } else if (last > first) {
      grids.push_back(readVtuPieces(path, first, last - first));
    }
    // Global point ids, when the pieces carry them: take them out of the fields.
    const std::string idName = !idx.globalIds.empty() ? idx.globalIds : "GlobalNodeIds";
    bool anyIds = false;
    std::vector<std::vector<uint64_t>> ids(grids.size());
    for (size_t k = 0; k < grids.size(); ++k) {
      auto& pd = grids[k].pointData;
      auto it = std::find_if(pd.begin(), pd.end(), [&](const DataArray& a) { return a.name == idName; });
      if (it == pd.end()) continue;
      anyIds = true;
      for (double v : it->values) {
        if (!(v >= 0 && v < 9.0e15) || v != double(uint64_t(v)))
          throw InputError(grids[k].source + ": global point id " + std::to_string(v) + " is not a whole number >= 0");
        ids[k].push_back(uint64_t(v));
      }
      pd.erase(it);
    }
    for (size_t k = 0; k < grids.size(); ++k)
      if (anyIds && ids[k].empty()) throw InputError(grids[k].source + ": has no global point ids ('" + idName + "'), other pieces do");
    share.order = anyIds ? NodeOrder::GlobalIds : NodeOrder::Coordinates;
    // One TetMesh of this rank's pieces.
    for (size_t k = 0; k < grids.size(); ++k) {
      canonicalPointOrder(grids[k], anyIds ? &ids[k] : nullptr);
      TetrahedralizeReport rep;
      appendMesh(share.mesh, tetrahedralize(grids[k], options.tetrahedralize, &rep));
      if (anyIds) share.globalIds.insert(share.globalIds.end(), ids[k].begin(), ids[k].end());
      if (k == 0) {
        share.report = rep;
      } else {
        share.report.inputCells += rep.inputCells, share.report.tets += rep.tets;
        share.report.zeroVolume += rep.zeroVolume, share.report.inverted += rep.inverted;
        share.report.lowerDimensional += rep.lowerDimensional, share.report.mergedPoints += rep.mergedPoints;
      }
      if (options.keepGrids) share.grids.push_back(std::move(grids[k]));
    }
  });
  // The ranks agree on the field (its name from the first rank with pieces).
  double who = share.pieces ? double(me) : double(P);
  t.allreduceMin(std::span<double>(&who, 1));
  if (who < P) {
    const std::string field = t.broadcastString(share.mesh.field, int(who));
    if (share.pieces && field != share.mesh.field)
      throw InputError(path + ": pieces disagree on the field: '" + field + "' on rank " + std::to_string(int(who)) +
                       ", '" + share.mesh.field + "' on rank " + std::to_string(me));
    share.mesh.field = field;
  }
  if (t.any(share.pieces && share.order == NodeOrder::GlobalIds) && t.any(share.pieces && share.order != NodeOrder::GlobalIds))
    throw InputError(path + ": some pieces carry global point ids, others do not");
  share.distribution = Distribution::AsGiven;
}

}  // namespace

std::vector<std::string> seriesFiles(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (auto& a : args) {
    if (endsWith(a, ".pvd")) {
      auto f = readPvdFiles(a);
      out.insert(out.end(), f.begin(), f.end());
    } else {
      out.push_back(a);
    }
  }
  if (out.empty()) throw InputError("no mesh file given");
  return out;
}

MeshShare readMeshShare(const std::string& path, const ReadOptions& options, Transport& t) {
  MeshShare share;
  share.path = path;
  if (options.q.empty() && (endsWith(path, ".pvtu") || endsWith(path, ".vtu"))) {
    int pieces = 1;
    if (endsWith(path, ".vtu")) {
      rootOrFail(t, [&] { readVtuPieces(path, 0, 0, &pieces); });
      double n = pieces;
      t.broadcast(std::span<double>(&n, 1), 0);
      pieces = int(n);
    }
    if (endsWith(path, ".pvtu") || (pieces > 1 && t.size() > 1)) {
      readPieces(share, path, options, t);
      share.report.field = share.mesh.field;
      return share;
    }
  }
  rootOrFail(t, [&] {
    UnstructuredGrid g = options.q.empty() ? readMesh(path) : readPlot3d(path, options.q);
    share.mesh = tetrahedralize(g, options.tetrahedralize, &share.report);
    share.pieces = 1;
    if (options.keepGrids) share.grids.push_back(std::move(g));
  });
  // Every rank learns the field's name and kind.
  share.mesh.field = t.broadcastString(share.mesh.field, 0);
  share.report.field = share.mesh.field;
  share.order = NodeOrder::PointIndex;
  share.distribution = Distribution::RoundRobin;
  return share;
}

}  // namespace tetvr
