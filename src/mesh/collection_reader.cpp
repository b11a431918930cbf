// The XML indexes that point at other files: .pvtu (pieces of one mesh) and
// .pvd (a collection of time steps), and the one-process read of a .pvtu.
#include <pugixml.hpp>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "io/input_file.hpp"
#include "mesh/pvtu_piece.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {
namespace {

std::string dirOf(const std::string& path) {
  auto slash = path.find_last_of('/');
  return slash == std::string::npos ? "" : path.substr(0, slash + 1);
}
std::string resolve(const std::string& dir, const std::string& file) {
  return !file.empty() && file[0] == '/' ? file : dir + file;
}
pugi::xml_node loadRoot(pugi::xml_document& doc, const std::string& path, const char* type) {
  std::string text = io::readInputFile(path, type[0] == 'C' ? ".pvd collection" : ".pvtu index");
  auto res = doc.load_buffer(text.data(), text.size());
  if (!res) throw InputError(path + ": XML error: " + res.description() + " at byte " + std::to_string(res.offset));
  auto root = doc.child("VTKFile");
  if (!root) throw InputError(path + ": no <VTKFile> element");
  if (std::string(root.attribute("type").value()) != type)
    throw InputError(path + ": VTKFile type '" + root.attribute("type").value() + "', expected " + type);
  return root;
}

int componentsOf(pugi::xml_node a, const std::string& path) {
  auto attr = a.attribute("NumberOfComponents");
  if (!attr) return 1;
  const std::string v = attr.value();
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || errno || n < 1 || n > 1024)
    throw InputError(path + ": <PDataArray Name=\"" + a.attribute("Name").value() + "\"> has NumberOfComponents '" +
                     v.substr(0, 40) + "': expected a whole number in [1, 1024]");
  return int(n);
}

// Two entries naming one file (by any spelling, a symlink or a hard link):
// its cells would be drawn twice.
void refuseDuplicatePieces(const std::vector<std::string>& pieces, const std::vector<std::string>& given,
                           const std::string& path) {
  namespace fs = std::filesystem;
  struct Key {
    std::string name;
    dev_t dev = 0;
    ino_t ino = 0;
    bool stat = false;
  };
  std::vector<Key> keys;
  for (const std::string& p : pieces) {
    Key k;
    std::error_code ec;
    k.name = fs::absolute(fs::path(p), ec).lexically_normal().string();
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0) k.dev = st.st_dev, k.ino = st.st_ino, k.stat = true;
    keys.push_back(k);
  }
  for (size_t i = 0; i < keys.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (keys[i].name == keys[j].name || (keys[i].stat && keys[j].stat && keys[i].dev == keys[j].dev && keys[i].ino == keys[j].ino))
        throw InputError(path + ": piece " + std::to_string(i) + " ('" + given[i] + "') is the same file as piece " +
                         std::to_string(j) + " ('" + given[j] + "'): a piece listed twice would be drawn twice");
}

}  // namespace

PvtuIndex readPvtuIndex(const std::string& path) {
  pugi::xml_document doc;
  auto grid = loadRoot(doc, path, "PUnstructuredGrid").child("PUnstructuredGrid");
  if (!grid) throw InputError(path + ": no <PUnstructuredGrid> element");
  PvtuIndex idx;
  const std::string dir = dirOf(path);
  for (auto a : grid.child("PPointData").children("PDataArray")) {
    idx.pointArrays.push_back(a.attribute("Name").value());
    idx.pointComponents.push_back(componentsOf(a, path));
  }
  for (auto a : grid.child("PCellData").children("PDataArray")) {
    idx.cellArrays.push_back(a.attribute("Name").value());
    idx.cellComponents.push_back(componentsOf(a, path));
  }
  for (auto* set : {&idx.pointArrays, &idx.cellArrays})
    for (size_t i = 0; i < set->size(); ++i)
      for (size_t j = 0; j < i; ++j)
        if ((*set)[i] == (*set)[j])
          throw InputError(path + ": declares the " + (set == &idx.pointArrays ? "point" : "cell") + " array '" +
                           (*set)[i] + "' twice");
  idx.globalIds = grid.child("PPointData").attribute("GlobalIds").value();
  std::vector<std::string> given;
  for (auto p : grid.children("Piece")) {
    std::string src = p.attribute("Source").value();
    if (src.empty()) throw InputError(path + ": a <Piece> has no Source");
    given.push_back(src);
    idx.pieces.push_back(resolve(dir, src));
  }
  if (idx.pieces.empty()) throw InputError(path + ": no <Piece> elements");
  refuseDuplicatePieces(idx.pieces, given, path);
  return idx;
}

UnstructuredGrid readPvtu(const std::string& path) {
  const PvtuIndex idx = readPvtuIndex(path);
  std::vector<mesh::Piece> pieces;
  std::string sig;
  size_t sigFrom = 0;
  bool withIds = false, withoutIds = false;
  for (size_t k = 0; k < idx.pieces.size(); ++k) {
    mesh::Piece p = mesh::readPvtuPiece(idx, k, path);
    if (p.empty()) continue;  // nothing to add (docs/formats.md)
    const std::string s = mesh::arraySignature(p.grid);
    if (sig.empty()) sig = s, sigFrom = k;
    else mesh::checkSameArrays(sig, idx.pieces[sigFrom], s, idx.pieces[k]);
    (p.hasIds ? withIds : withoutIds) = true;
    if (withIds && withoutIds)
      throw InputError(p.grid.source + ": " + (p.hasIds ? "carries" : "lacks") + " global point ids ('" +
                       (idx.globalIds.empty() ? "GlobalNodeIds" : idx.globalIds) + "'), the pieces before it " +
                       (p.hasIds ? "do not" : "do"));
    pieces.push_back(std::move(p));
  }
  UnstructuredGrid all;
  all.source = path;
  if (pieces.empty()) throw InputError(path + ": every piece is empty: the mesh has no points and no cells");
  // Concatenated, the arrays in the first piece's order.
  const std::vector<DataArray>& proto0 = pieces[0].grid.pointData;
  const std::vector<DataArray>& proto1 = pieces[0].grid.cellData;
  for (auto& a : proto0) all.pointData.push_back({a.name, a.components, {}});
  for (auto& a : proto1) all.cellData.push_back({a.name, a.components, {}});
  std::vector<uint64_t> ids;
  for (mesh::Piece& p : pieces) {
    UnstructuredGrid& g = p.grid;
    const int64_t base = int64_t(all.pointCount());
    all.points.insert(all.points.end(), g.points.begin(), g.points.end());
    for (size_t c = 0; c < g.cellCount(); ++c) {
      all.types.push_back(g.types[c]);
      for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) all.connectivity.push_back(g.connectivity[size_t(k)] + base);
      all.offsets.push_back(int64_t(all.connectivity.size()));
    }
    auto append = [](std::vector<DataArray>& to, const std::vector<DataArray>& from) {
      for (auto& a : to) {
        auto it = std::find_if(from.begin(), from.end(), [&](const DataArray& x) { return x.name == a.name; });
        a.values.insert(a.values.end(), it->values.begin(), it->values.end());
      }
    };
    append(all.pointData, g.pointData);
    append(all.cellData, g.cellData);
    ids.insert(ids.end(), p.ids.begin(), p.ids.end());
  }
  all.validate();
  if (withIds) {
    // Equal ids must name coinciding points (else merging them would move
    // points and drop cells silently).
    std::vector<mesh::IdRecord> rec;
    rec.reserve(ids.size());
    for (size_t k = 0; k < pieces.size(); ++k)
      for (size_t i = 0; i < pieces[k].ids.size(); ++i) rec.push_back(mesh::idRecord(pieces[k], i, uint32_t(k)));
    mesh::checkGlobalIds(rec, [&](uint64_t k) { return pieces[size_t(k)].grid.source; });
    pieces.clear();
    std::vector<uint64_t> uniq = ids;
    std::sort(uniq.begin(), uniq.end());
    uniq.erase(std::unique(uniq.begin(), uniq.end()), uniq.end());
    std::vector<int64_t> where(ids.size());
    for (size_t i = 0; i < ids.size(); ++i)
      where[i] = int64_t(std::lower_bound(uniq.begin(), uniq.end(), ids[i]) - uniq.begin());
    UnstructuredGrid m;
    m.source = path;
    m.points.assign(uniq.size() * 3, 0.0);
    for (size_t i = 0; i < ids.size(); ++i)
      for (int a = 0; a < 3; ++a) m.points[3 * size_t(where[i]) + size_t(a)] = all.points[3 * i + size_t(a)];
    for (auto& a : all.pointData) {
      DataArray d{a.name, a.components, std::vector<double>(uniq.size() * size_t(a.components))};
      for (size_t i = 0; i < ids.size(); ++i)
        for (int k = 0; k < a.components; ++k)
          d.values[size_t(where[i]) * size_t(a.components) + size_t(k)] = a.values[i * size_t(a.components) + size_t(k)];
      m.pointData.push_back(std::move(d));
    }
    m.types = std::move(all.types);
    m.offsets = std::move(all.offsets);
    m.connectivity = std::move(all.connectivity);
    for (auto& v : m.connectivity) v = where[size_t(v)];
    m.cellData = std::move(all.cellData);
    all = std::move(m);
    all.validate();
  }
  return all;
}

std::vector<std::string> readPvdFiles(const std::string& path) {
  pugi::xml_document doc;
  auto coll = loadRoot(doc, path, "Collection").child("Collection");
  if (!coll) throw InputError(path + ": no <Collection> element");
  struct Step {
    double t;
    std::string file;
  };
  std::vector<Step> steps;
  const std::string dir = dirOf(path);
  size_t withTime = 0;
  for (auto d : coll.children("DataSet")) {
    std::string f = d.attribute("file").value();
    const std::string entry = "<DataSet> " + std::to_string(steps.size());
    if (f.empty()) throw InputError(path + ": " + entry + " has no file");
    double t = double(steps.size());
    if (auto a = d.attribute("timestep")) {
      ++withTime;
      const std::string v = a.value();
      const char* b = v.c_str();
      while (*b == ' ' || *b == '\t' || *b == '\n' || *b == '\r') ++b;
      char* end = nullptr;
      t = std::strtod(b, &end);
      while (end && (*end == ' ' || *end == '\t' || *end == '\n' || *end == '\r')) ++end;
      if (end == b || *end) throw InputError(path + ": " + entry + " ('" + f + "') has timestep '" + v.substr(0, 40) + "': not a number");
      if (!std::isfinite(t)) throw InputError(path + ": " + entry + " ('" + f + "') has timestep '" + v.substr(0, 40) + "': not a finite number");
    }
    steps.push_back({t, resolve(dir, f)});
  }
  if (steps.empty()) throw InputError(path + ": no <DataSet> elements");
  if (withTime != 0 && withTime != steps.size())
    throw InputError(path + ": " + std::to_string(withTime) + " of " + std::to_string(steps.size()) +
                     " <DataSet> elements have a timestep: give every one a timestep, or none (then they play in order)");
  // Unsorted time steps play in time order, as in ParaView.
  std::stable_sort(steps.begin(), steps.end(), [](const Step& a, const Step& b) { return a.t < b.t; });
  std::vector<std::string> files;
  for (size_t i = 0; i < steps.size(); ++i) {
    if (i && steps[i].t == steps[i - 1].t) {
      char t[64];
      std::snprintf(t, sizeof t, "%.17g", steps[i].t);
      throw InputError(path + ": several data sets at time step " + t + " ('" + steps[i - 1].file + "', '" + steps[i].file +
                       "'): put the parts of one step in a .pvtu");
    }
    files.push_back(steps[i].file);
  }
  return files;
}

}  // namespace tetvr
