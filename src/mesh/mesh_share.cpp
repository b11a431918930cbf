// Collective reading: pieces spread over the ranks, a one-piece .vtu read
// in shares by every rank (mesh/vtu_share.hpp), other files on rank 0.
#include "tetvr/mesh_share.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>

#include "mesh/pvtu_piece.hpp"
#include "mesh/vtu_share.hpp"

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

// An error every rank raises together (each then exits cleanly; the CLI
// prints it once).
[[noreturn]] void sharedFail(const std::string& what) { throw SharedInputError(what); }

// Reads this rank's pieces of a .pvtu or a multi-piece .vtu, with the checks
// of mesh/pvtu_piece.hpp (the same as readPvtu's), across the ranks too.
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
      total = mesh::probeVtu(path).pieces;
    }
  });
  double n = double(total);
  t.broadcast(std::span<double>(&n, 1), 0);
  total = int(n);
  if (pvtu) {
    std::string packed;
    if (me == 0) {
      for (auto& s : idx.pieces) packed += s + '\n';
      for (size_t i = 0; i < idx.pointArrays.size(); ++i) packed += "p" + std::to_string(idx.pointComponents[i]) + " " + idx.pointArrays[i] + '\n';
      for (size_t i = 0; i < idx.cellArrays.size(); ++i) packed += "c" + std::to_string(idx.cellComponents[i]) + " " + idx.cellArrays[i] + '\n';
    }
    packed = t.broadcastString(packed, 0);
    const std::string ids = t.broadcastString(idx.globalIds, 0);
    idx = PvtuIndex{};
    idx.globalIds = ids;
    int line = 0;
    for (size_t a = 0, b; (b = packed.find('\n', a)) != std::string::npos; a = b + 1, ++line) {
      const std::string item = packed.substr(a, b - a);
      if (line < total) {
        idx.pieces.push_back(item);
        continue;
      }
      const size_t sp = item.find(' ');
      (item[0] == 'p' ? idx.pointArrays : idx.cellArrays).push_back(item.substr(sp + 1));
      (item[0] == 'p' ? idx.pointComponents : idx.cellComponents).push_back(std::atoi(item.c_str() + 1));
    }
  }
  const std::string idName = !idx.globalIds.empty() ? idx.globalIds : "GlobalNodeIds";
  auto pieceName = [&](uint64_t k) {
    return pvtu ? idx.pieces[size_t(k)] : path + " (piece " + std::to_string(k) + ")";
  };
  // Contiguous runs of pieces: rank r reads [r N / P, (r + 1) N / P).
  const int first = int(int64_t(total) * me / P), last = int(int64_t(total) * (me + 1) / P);
  std::vector<mesh::Piece> pieces;
  std::vector<uint64_t> pieceIndex;
  std::string sig, sigFrom;
  allOrFail(t, [&] {
    if (pvtu) {
      for (int i = first; i < last; ++i) {
        mesh::Piece p = mesh::readPvtuPiece(idx, size_t(i), path);
        if (p.empty()) continue;  // an empty piece adds nothing (docs/formats.md)
        pieces.push_back(std::move(p));
        pieceIndex.push_back(uint64_t(i));
      }
    } else if (last > first) {
      UnstructuredGrid g = readVtuPieces(path, first, last - first);
      if (g.pointCount() || g.cellCount()) {
        pieces.push_back(mesh::pieceOf(std::move(g), idName));
        pieceIndex.push_back(uint64_t(first));
      }
    }
    for (size_t k = 0; k < pieces.size(); ++k) {
      const std::string s = mesh::arraySignature(pieces[k].grid);
      if (k == 0) sig = s, sigFrom = pieces[k].grid.source;
      else mesh::checkSameArrays(sig, sigFrom, s, pieces[k].grid.source);
      if (pieces[k].hasIds != pieces[0].hasIds)
        throw InputError(pieces[k].grid.source + ": " + (pieces[k].hasIds ? "carries" : "lacks") + " global point ids ('" +
                         idName + "'), " + pieces[0].grid.source + " " + (pieces[k].hasIds ? "does not" : "does"));
    }
  });
  share.pieces = pieces.size();
  // Every rank's pieces have the arrays of the first rank with pieces.
  double who = pieces.empty() ? double(P) : double(me);
  t.allreduceMin(std::span<double>(&who, 1));
  if (who >= P) sharedFail(path + ": every piece is empty: the mesh has no points and no cells");
  const int owner = int(who);
  const std::string sig0 = t.broadcastString(sig, owner), from0 = t.broadcastString(sigFrom, owner);
  allOrFail(t, [&] {
    if (!pieces.empty()) mesh::checkSameArrays(sig0, from0, sig, sigFrom);
  });
  double idsAgree[2] = {!pieces.empty() && pieces[0].hasIds ? 1.0 : 0.0, !pieces.empty() && !pieces[0].hasIds ? 1.0 : 0.0};
  t.allreduceMax(idsAgree);
  if (idsAgree[0] > 0 && idsAgree[1] > 0) sharedFail(path + ": some pieces carry global point ids ('" + idName + "'), others do not");
  const bool anyIds = idsAgree[0] > 0;
  share.order = anyIds ? NodeOrder::GlobalIds : NodeOrder::Coordinates;
  // Equal ids must name coinciding points, whichever ranks read them: each
  // id is checked by rank id mod P.
  if (anyIds) {
    // Straight into each destination's bytes (24 bytes a point, once).
    std::vector<size_t> count(static_cast<size_t>(P), 0);
    for (const mesh::Piece& p : pieces)
      for (uint64_t id : p.ids) ++count[size_t(id % uint64_t(P))];
    std::vector<std::vector<std::byte>> out(static_cast<size_t>(P));
    for (int d = 0; d < P; ++d) out[size_t(d)].resize(count[size_t(d)] * sizeof(mesh::IdRecord)), count[size_t(d)] = 0;
    for (size_t k = 0; k < pieces.size(); ++k)
      for (size_t i = 0; i < pieces[k].ids.size(); ++i) {
        const mesh::IdRecord r = mesh::idRecord(pieces[k], i, uint32_t(pieceIndex[k]));
        const size_t d = size_t(r.id % uint64_t(P));
        std::memcpy(out[d].data() + count[d]++ * sizeof r, &r, sizeof r);
      }
    std::vector<size_t> sizes;
    std::vector<std::byte> in = P > 1 ? t.allToAll(out, &sizes) : std::move(out[0]);
    out.clear();
    std::vector<mesh::IdRecord> rec(in.size() / sizeof(mesh::IdRecord));
    if (!rec.empty()) std::memcpy(rec.data(), in.data(), rec.size() * sizeof(mesh::IdRecord));
    in = {};
    allOrFail(t, [&] { mesh::checkGlobalIds(rec, pieceName); });
  }
  // The field: the one asked for, else the index's first (or the first
  // array of the first rank's first piece), the same on every rank.
  TetrahedralizeOptions topt = options.tetrahedralize;
  if (topt.field.empty()) {
    std::string f = mesh::defaultField(pvtu ? &idx : nullptr, pieces.empty() ? nullptr : &pieces[0].grid);
    topt.field = t.broadcastString(f, owner);
  }
  allOrFail(t, [&] {
    // One TetMesh of this rank's pieces.
    for (size_t k = 0; k < pieces.size(); ++k) {
      UnstructuredGrid& g = pieces[k].grid;
      canonicalPointOrder(g, anyIds ? &pieces[k].ids : nullptr);
      TetrahedralizeReport rep;
      if (g.cellCount() == 0) {
        g.validate();  // points alone: nothing to draw
        rep.field = topt.field;
      } else {
        appendMesh(share.mesh, tetrahedralize(g, topt, &rep));
      }
      if (share.mesh.field.empty()) share.mesh.field = rep.field;
      if (anyIds && g.cellCount() > 0) share.globalIds.insert(share.globalIds.end(), pieces[k].ids.begin(), pieces[k].ids.end());
      if (k == 0) {
        share.report = rep;
      } else {
        share.report.inputCells += rep.inputCells, share.report.tets += rep.tets;
        share.report.zeroVolume += rep.zeroVolume, share.report.inverted += rep.inverted;
        share.report.lowerDimensional += rep.lowerDimensional, share.report.mergedPoints += rep.mergedPoints;
        for (auto [type, count] : rep.cellTypes) share.report.cellTypes[type] += count;
        if (!rep.field.empty()) share.report.field = rep.field, share.report.fieldFromCells = rep.fieldFromCells,
                                share.report.cellToPoint = rep.cellToPoint, share.report.fieldIsMagnitude = rep.fieldIsMagnitude;
      }
      if (options.keepGrids) share.grids.push_back(std::move(g));
    }
  });
  // The ranks agree on the field (its name from the first rank with pieces).
  const std::string field = t.broadcastString(share.mesh.field, owner);
  if (t.any(share.pieces && field != share.mesh.field))
    sharedFail(path + ": pieces disagree on the field ('" + field + "' on rank " + std::to_string(owner) + ")");
  share.mesh.field = field;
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

std::vector<std::string> inputFilesOf(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const std::string& p : paths) {
    out.push_back(p);
    try {
      if (endsWith(p, ".pvd")) {
        // Its steps and their pieces, one level down (a .pvd among the steps,
        // itself even, is not a mesh: its reader says so).
        for (const std::string& f : readPvdFiles(p)) {
          out.push_back(f);
          try {
            if (endsWith(f, ".pvtu"))
              for (const std::string& piece : readPvtuIndex(f).pieces) out.push_back(piece);
          } catch (const InputError&) {
          } catch (const IoError&) {
          }
        }
      } else if (endsWith(p, ".pvtu")) {
        for (const std::string& f : readPvtuIndex(p).pieces) out.push_back(f);
      }
    } catch (const InputError&) {
    } catch (const IoError&) {
    }
  }
  return out;
}

namespace {
// FNV-1a over bytes: a fingerprint, not a security hash.
uint64_t fnv(uint64_t h, const void* data, size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}
constexpr uint64_t kFnvBasis = 14695981039346656037ull;
}  // namespace

SeriesReader::Shape SeriesReader::shapeOf(const MeshShare& s) {
  Shape k;
  k.pieces = s.pieces;
  k.nodes = s.mesh.nodes.size();
  k.cells = s.mesh.cells.size();
  uint64_t h = kFnvBasis;
  for (const Node& n : s.mesh.nodes) {
    const float xyz[3] = {n.x, n.y, n.z};
    h = fnv(h, xyz, sizeof xyz);
  }
  k.points = h;
  k.connectivity = fnv(kFnvBasis, s.mesh.cells.data(), s.mesh.cells.size() * sizeof(Cell));
  k.ids = fnv(kFnvBasis, s.globalIds.data(), s.globalIds.size() * sizeof(uint64_t));
  return k;
}

MeshShare SeriesReader::read(const std::string& path, const std::string& q) {
  const size_t step = m_steps;
  if (!q.empty()) m_options.q = q;
  MeshShare share;
  try {
    share = readMeshShare(path, m_options, m_t);
  } catch (const InputError& e) {
    if (step == 0) throw;
    const std::string what = "time step " + std::to_string(step) + " of the series: " + e.what();
    if (dynamic_cast<const SharedError*>(&e)) throw SharedInputError(what);
    throw InputError(what);
  }
  ++m_steps;
  if (step == 0) {
    m_first = path;
    m_shape = shapeOf(share);
    if (m_options.tetrahedralize.field.empty()) m_options.tetrahedralize.field = share.mesh.field;
    return share;
  }
  const Shape k = shapeOf(share);
  std::string why;
  if (k.pieces != m_shape.pieces) why = std::to_string(k.pieces) + " pieces here, " + std::to_string(m_shape.pieces) + " in the first step";
  else if (k.nodes != m_shape.nodes) why = std::to_string(k.nodes) + " points here, " + std::to_string(m_shape.nodes) + " in the first step";
  else if (k.cells != m_shape.cells) why = std::to_string(k.cells) + " tetrahedra here, " + std::to_string(m_shape.cells) + " in the first step";
  else if (k.points != m_shape.points) why = "its points are moved or in another order";
  else if (k.ids != m_shape.ids) why = "its global point ids differ";
  else if (k.connectivity != m_shape.connectivity) why = "its cells differ (other points, another order)";
  // Every rank's verdict; the first rank's reason is every rank's message.
  double bad = why.empty() ? double(m_t.size()) : double(m_t.rank());
  m_t.allreduceMin(std::span<double>(&bad, 1));
  if (bad < m_t.size()) {
    const int who = int(bad);
    const std::string reason = m_t.broadcastString(why, who);
    throw SharedInputError(path + ": time step " + std::to_string(step) + " does not hold the mesh of the first step " +
                           m_first + " (" + reason + (m_t.size() > 1 ? ", on rank " + std::to_string(who) : "") +
                           "): the steps of a series give new values for one mesh");
  }
  return share;
}

MeshShare readMeshShare(const std::string& path, const ReadOptions& options, Transport& t) {
  MeshShare share;
  share.path = path;
  const int P = t.size();
  std::string alone;  // why rank 0 reads the file alone (P > 1)
  if (options.q.empty() && (endsWith(path, ".pvtu") || endsWith(path, ".vtu"))) {
    mesh::VtuLayout layout;
    layout.pieces = 1;
    if (endsWith(path, ".vtu")) {
      rootOrFail(t, [&] { layout = mesh::probeVtu(path); });
      double n[2] = {double(layout.pieces), layout.shareable ? 1.0 : 0.0};
      t.broadcast(std::span<double>(n, 2), 0);
      layout.pieces = int(n[0]), layout.shareable = n[1] > 0;
      layout.why = t.broadcastString(layout.why, 0);
    }
    if (endsWith(path, ".pvtu") || (layout.pieces > 1 && P > 1)) {
      readPieces(share, path, options, t);
      share.report.field = share.mesh.field;
      return share;
    }
    if (P > 1 && layout.shareable && !options.tetrahedralize.mergePoints) {
      mesh::readSharedVtu(share, path, options, t);
      return share;
    }
    alone = layout.shareable ? "merging points (--merge-points) needs the whole mesh" : layout.why;
  } else {
    alone = "only .vtu and .pvtu files are read by every rank";
  }
  if (P > 1)
    share.note = path + " is read by rank 0 alone (" + alone + "): rank 0 holds the whole mesh; `tetvr split` writes it as a .pvtu whose pieces every rank reads";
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
