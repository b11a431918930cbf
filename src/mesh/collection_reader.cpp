// The XML indexes that point at other files: .pvtu (pieces of one mesh) and
// .pvd (a collection of time steps).
#include <pugixml.hpp>

#include <algorithm>

#include "mesh/byte_reader.hpp"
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
  std::string text = mesh::readFileBytes(path);
  auto res = doc.load_buffer(text.data(), text.size());
  if (!res) throw InputError(path + ": XML error: " + res.description() + " at byte " + std::to_string(res.offset));
  auto root = doc.child("VTKFile");
  if (!root) throw InputError(path + ": no <VTKFile> element");
  if (std::string(root.attribute("type").value()) != type)
    throw InputError(path + ": VTKFile type '" + root.attribute("type").value() + "', expected " + type);
  return root;
}

}  // namespace

PvtuIndex readPvtuIndex(const std::string& path) {
  pugi::xml_document doc;
  auto grid = loadRoot(doc, path, "PUnstructuredGrid").child("PUnstructuredGrid");
  if (!grid) throw InputError(path + ": no <PUnstructuredGrid> element");
  PvtuIndex idx;
  const std::string dir = dirOf(path);
  for (auto a : grid.child("PPointData").children("PDataArray")) idx.pointArrays.push_back(a.attribute("Name").value());
  for (auto a : grid.child("PCellData").children("PDataArray")) idx.cellArrays.push_back(a.attribute("Name").value());
  idx.globalIds = grid.child("PPointData").attribute("GlobalIds").value();
  for (auto p : grid.children("Piece")) {
    std::string src = p.attribute("Source").value();
    if (src.empty()) throw InputError(path + ": a <Piece> has no Source");
    idx.pieces.push_back(resolve(dir, src));
  }
  if (idx.pieces.empty()) throw InputError(path + ": no <Piece> elements");
  return idx;
}

UnstructuredGrid readPvtu(const std::string& path) {
  const PvtuIndex idx = readPvtuIndex(path);
  const std::string idName = idx.globalIds.empty() ? "GlobalNodeIds" : idx.globalIds;
  UnstructuredGrid all;
  all.source = path;
  std::vector<double> ids;
  bool withIds = true;
  for (auto& piece : idx.pieces) {
    UnstructuredGrid g = readVtu(piece);
    const int64_t base = int64_t(all.pointCount());
    all.points.insert(all.points.end(), g.points.begin(), g.points.end());
    for (size_t c = 0; c < g.cellCount(); ++c) {
      all.types.push_back(g.types[c]);
      for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k) all.connectivity.push_back(g.connectivity[size_t(k)] + base);
      all.offsets.push_back(int64_t(all.connectivity.size()));
    }
    auto append = [&](std::vector<DataArray>& to, std::vector<DataArray>& from, bool first) {
      for (auto& a : from) {
        auto it = std::find_if(to.begin(), to.end(), [&](const DataArray& x) { return x.name == a.name; });
        if (it == to.end()) {
          if (!first) throw InputError(piece + ": has array '" + a.name + "' that the first piece lacks");
          to.push_back(std::move(a));
        } else {
          it->values.insert(it->values.end(), a.values.begin(), a.values.end());
        }
      }
      if (to.size() != from.size()) throw InputError(piece + ": its arrays differ from the first piece's");
    };
    const bool first = &piece == &idx.pieces.front();
    append(all.pointData, g.pointData, first);
    append(all.cellData, g.cellData, first);
  }
  auto it = std::find_if(all.pointData.begin(), all.pointData.end(), [&](const DataArray& a) { return a.name == idName; });
  withIds = it != all.pointData.end();
  if (withIds) {
    ids = std::move(it->values);
    all.pointData.erase(it);
    std::vector<double> uniq = ids;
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
  }
  all.validate();
  return all;
}

std::vector<std::string> readPvdFiles(const std::string& path) {
  pugi::xml_document doc;
  auto coll = loadRoot(doc, path, "Collection").child("Collection");
  if (!coll) throw InputError(path + ": no <Collection> element");
  struct Step {
    double t;
    int part;
    std::string file;
  };
  std::vector<Step> steps;
  const std::string dir = dirOf(path);
  for (auto d : coll.children("DataSet")) {
    std::string f = d.attribute("file").value();
    if (f.empty()) throw InputError(path + ": a <DataSet> has no file");
    steps.push_back({d.attribute("timestep").as_double(double(steps.size())), d.attribute("part").as_int(0), resolve(dir, f)});
  }
  if (steps.empty()) throw InputError(path + ": no <DataSet> elements");
  std::stable_sort(steps.begin(), steps.end(), [](const Step& a, const Step& b) { return a.t < b.t; });
  std::vector<std::string> files;
  for (size_t i = 0; i < steps.size(); ++i) {
    if (i && steps[i].t == steps[i - 1].t)
      throw InputError(path + ": several parts at time step " + std::to_string(steps[i].t) +
                       " (put the parts of one step in a .pvtu)");
    files.push_back(steps[i].file);
  }
  return files;
}

}  // namespace tetvr
