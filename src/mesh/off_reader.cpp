// Classic tetrahedral .off: "nverts ntets", then "x y z s" per vertex, then four
// 0-based node indices per tet (an optional leading "4" per tet is accepted).
#include "io/input_file.hpp"
#include "mesh/byte_reader.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {

UnstructuredGrid readOff(const std::string& path) {
  mesh::ByteReader in(path, io::readInputFile(path, "OFF file"));
  auto first = in.token();
  if (first == "OFF" || first == "TOFF") first = in.token();  // tolerate a magic word
  if (first.empty()) in.fail("empty file: expected 'nverts ntets'");
  int64_t nv = 0;
  try {
    nv = std::stoll(std::string(first));
  } catch (...) {
    in.fail("expected the vertex count, found '" + std::string(first.substr(0, 40)) + "'");
  }
  int64_t nt = in.integer("tet count");
  if (nv < 0 || nt < 0) in.fail("negative counts");
  // Every value takes at least two bytes of text: reject absurd counts early.
  // (Divided, not multiplied: a count near 2^61 must not wrap past the check.)
  const uint64_t room = (in.remaining() + 16) / 8;
  if (uint64_t(nv) > room || uint64_t(nt) > room - uint64_t(nv))
    in.fail("counts " + std::to_string(nv) + " vertices, " + std::to_string(nt) +
            " tets are larger than the file can hold (truncated or wrong counts)");
  UnstructuredGrid g;
  g.source = path;
  g.points.resize(size_t(nv) * 3);
  DataArray s{"scalar", 1, std::vector<double>(size_t(nv))};
  for (int64_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) g.points[size_t(i) * 3 + k] = in.real("vertex coordinate");
    s.values[size_t(i)] = in.real("vertex scalar");
  }
  g.types.assign(size_t(nt), uint8_t(CellType::Tetra));
  g.offsets.resize(size_t(nt) + 1);
  g.connectivity.resize(size_t(nt) * 4);
  // Decide the tet layout from the first tet line: 4 or 5 tokens.
  size_t save = in.offset();
  in.skipSpace();
  auto l = in.line();
  int tokens = 0;
  for (size_t i = 0; i < l.size();) {
    while (i < l.size() && std::isspace(uint8_t(l[i]))) ++i;
    if (i < l.size()) ++tokens;
    while (i < l.size() && !std::isspace(uint8_t(l[i]))) ++i;
  }
  in.seek(save);
  bool counted = tokens == 5;
  for (int64_t t = 0; t < nt; ++t) {
    if (counted && in.integer("tet vertex count") != 4) in.fail("tet " + std::to_string(t) + " does not have 4 vertices");
    for (int k = 0; k < 4; ++k) g.connectivity[size_t(t) * 4 + k] = in.integer("tet vertex index");
    g.offsets[size_t(t) + 1] = (t + 1) * 4;
  }
  if (!in.atEnd()) in.fail("unexpected data after " + std::to_string(nt) + " tets (wrong counts?)");
  g.pointData.push_back(std::move(s));
  g.validate();
  return g;
}

}  // namespace tetvr
