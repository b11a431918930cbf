// The rules for .pvtu pieces and .pvd series (docs/formats.md), each on the
// one-process reader (readPvtu: info, tetvr.read, the viewer) and on the
// collective one (readMeshShare at 1, 2 and 3 ranks: render), which must
// agree: the same error, naming the same files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "comm/local_transport.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/mesh_share.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

namespace fs = std::filesystem;

// A fresh folder per test.
std::string folder() { return tetvr::test::testFolder("pieces"); }

using tetvr::test::putFile;

struct PieceSpec {
  std::vector<std::array<double, 3>> points;
  std::vector<std::string> ids;  // as written (may be "nan")
  std::string temp;              // the values of "temp"
  int velComponents = 3;
  bool withVel = true, withIds = true;
  std::string tempName = "temp";
};

// One tetrahedron (points 0..3) in ASCII VTU.
std::string piece(const PieceSpec& s) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\"><UnstructuredGrid>\n"
    << "<Piece NumberOfPoints=\"" << s.points.size() << "\" NumberOfCells=\"" << (s.points.empty() ? 0 : 1) << "\">\n"
    << "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">";
  for (auto& p : s.points) o << p[0] << " " << p[1] << " " << p[2] << " ";
  o << "</DataArray></Points>\n<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    << (s.points.empty() ? "" : "0 1 2 3") << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    << (s.points.empty() ? "" : "4") << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    << (s.points.empty() ? "" : "10") << "</DataArray></Cells>\n";
  if (!s.points.empty()) {
    o << "<PointData><DataArray type=\"Float64\" Name=\"" << s.tempName << "\" format=\"ascii\">" << s.temp << "</DataArray>\n";
    if (s.withVel) {
      o << "<DataArray type=\"Float64\" Name=\"vel\" NumberOfComponents=\"" << s.velComponents << "\" format=\"ascii\">";
      for (size_t i = 0; i < s.points.size() * size_t(s.velComponents); ++i) o << "1 ";
      o << "</DataArray>\n";
    }
    if (s.withIds) {
      o << "<DataArray type=\"Float64\" Name=\"GlobalNodeIds\" format=\"ascii\">";
      for (auto& i : s.ids) o << i << " ";
      o << "</DataArray>\n";
    }
    o << "</PointData>\n";
  }
  o << "</Piece></UnstructuredGrid></VTKFile>\n";
  return o.str();
}

std::string index(const std::vector<std::string>& pieces, bool declareVel = true, int velComponents = 3) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\"><PUnstructuredGrid>\n"
    << "<PPointData GlobalIds=\"GlobalNodeIds\"><PDataArray Name=\"temp\"/>";
  if (declareVel) o << "<PDataArray Name=\"vel\" NumberOfComponents=\"" << velComponents << "\"/>";
  o << "</PPointData>\n";
  for (auto& p : pieces) o << "<Piece Source=\"" << p << "\"/>\n";
  o << "</PUnstructuredGrid></VTKFile>\n";
  return o.str();
}

const std::array<double, 3> kP[5] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
PieceSpec first() { return {{kP[0], kP[1], kP[2], kP[3]}, {"0", "1", "2", "3"}, "0 1 2 3"}; }
PieceSpec second() { return {{kP[1], kP[2], kP[3], kP[4]}, {"1", "2", "3", "4"}, "1 2 3 4"}; }

// The error of readPvtu, and of readMeshShare on P ranks (the same on every rank).
std::string pvtuError(const std::string& path) {
  try {
    readPvtu(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
std::string shareError(const std::string& path, int P) {
  std::vector<std::string> msgs(static_cast<size_t>(P));
  comm::LocalGroup::run(P, [&](Transport& t) {
    try {
      readMeshShare(path, ReadOptions{}, t);
    } catch (const InputError& e) {
      msgs[size_t(t.rank())] = e.what();
    }
  });
  for (auto& m : msgs) EXPECT_EQ(m, msgs[0]) << "every rank fails alike";
  return msgs[0];
}

// Both readers refuse `path` with a message holding every one of `what`.
void expectRefused(const std::string& path, const std::vector<std::string>& what) {
  std::vector<std::pair<std::string, std::string>> got = {{"readPvtu", pvtuError(path)}};
  for (int P : {1, 2, 3}) got.push_back({"readMeshShare np" + std::to_string(P), shareError(path, P)});
  for (auto& [who, msg] : got) {
    EXPECT_FALSE(msg.empty()) << who << " accepted " << path;
    for (auto& w : what) EXPECT_NE(msg.find(w), std::string::npos) << who << ": '" << msg << "' lacks '" << w << "'";
  }
}

}  // namespace

TEST(Pieces, TwoGoodPiecesReadAlikeEverywhere) {
  const std::string d = folder();
  putFile(d, "a.vtu", piece(first()));
  putFile(d, "b.vtu", piece(second()));
  const std::string p = putFile(d, "m.pvtu", index({"a.vtu", "b.vtu"}));
  UnstructuredGrid g = readPvtu(p);
  EXPECT_EQ(g.pointCount(), 5u);  // the three shared points merged by id
  EXPECT_EQ(g.cellCount(), 2u);
  for (int P : {1, 2, 3}) EXPECT_EQ(shareError(p, P), "") << P;
}

TEST(Pieces, AnEmptyPieceIsSkipped) {
  const std::string d = folder();
  putFile(d, "a.vtu", piece(first()));
  putFile(d, "e.vtu", piece(PieceSpec{}));  // no points, no cells, no arrays
  putFile(d, "b.vtu", piece(second()));
  const std::string p = putFile(d, "m.pvtu", index({"a.vtu", "e.vtu", "b.vtu"}));
  EXPECT_EQ(readPvtu(p).cellCount(), 2u);
  for (int P : {1, 2, 3, 4}) {
    std::vector<size_t> tets(static_cast<size_t>(P));
    comm::LocalGroup::run(P, [&](Transport& t) {
      try {
        tets[size_t(t.rank())] = readMeshShare(p, ReadOptions{}, t).mesh.cells.size();
      } catch (const std::exception& e) {
        ADD_FAILURE() << "np" << P << " rank " << t.rank() << ": " << e.what();
      }
    });
    size_t sum = 0;
    for (size_t n : tets) sum += n;
    EXPECT_EQ(sum, 2u) << "np" << P;
  }
  const std::string all = putFile(d, "empty.pvtu", index({"e.vtu"}));
  expectRefused(all, {"every piece is empty"});
}

TEST(Pieces, APieceListedTwiceIsRefused) {
  const std::string d = folder();
  putFile(d, "a.vtu", piece(first()));
  putFile(d, "b.vtu", piece(second()));
  expectRefused(putFile(d, "m.pvtu", index({"a.vtu", "b.vtu", "./a.vtu"})), {"m.pvtu", "'./a.vtu'", "'a.vtu'", "twice"});
  // The same file through a symlink or a hard link.
  fs::create_symlink("b.vtu", d + "/link.vtu");
  expectRefused(putFile(d, "s.pvtu", index({"a.vtu", "b.vtu", "link.vtu"})), {"'link.vtu'", "'b.vtu'"});
  fs::create_hard_link(d + "/a.vtu", d + "/hard.vtu");
  expectRefused(putFile(d, "h.pvtu", index({"hard.vtu", "b.vtu", "a.vtu"})), {"'hard.vtu'", "'a.vtu'"});
}

TEST(Pieces, ComponentCountsMustAgree) {
  const std::string d = folder();
  putFile(d, "a.vtu", piece(first()));
  PieceSpec s = second();
  s.velComponents = 2;
  putFile(d, "b.vtu", piece(s));
  // Declared in the index: the piece against the index.
  expectRefused(putFile(d, "m.pvtu", index({"a.vtu", "b.vtu"})), {"b.vtu", "'vel'", "2 components", "declares 3"});
  // Not declared: the two pieces against each other (on different ranks at np2, np3).
  expectRefused(putFile(d, "u.pvtu", index({"a.vtu", "b.vtu"}, false)), {"a.vtu", "b.vtu", "'vel'", "3 components", "2 in"});
  // An array one piece lacks.
  PieceSpec n = second();
  n.withVel = false;
  putFile(d, "c.vtu", piece(n));
  expectRefused(putFile(d, "l.pvtu", index({"a.vtu", "c.vtu"}, false)), {"c.vtu", "lacks point array 'vel'", "a.vtu"});
}

TEST(Pieces, GlobalIdsAreCheckedOnEveryPath) {
  const std::string d = folder();
  putFile(d, "a.vtu", piece(first()));
  putFile(d, "b.vtu", piece(second()));
  PieceSpec s = second();
  s.ids = {"1", "nan", "3", "4"};
  putFile(d, "nan.vtu", piece(s));
  expectRefused(putFile(d, "n.pvtu", index({"a.vtu", "nan.vtu"})), {"nan.vtu", "point 1", "global id nan"});
  s.ids = {"1", "2.5", "3", "4"};
  putFile(d, "frac.vtu", piece(s));
  expectRefused(putFile(d, "f.pvtu", index({"a.vtu", "frac.vtu"})), {"frac.vtu", "2.5"});
  // Id 0 on (1, 1, 1) here, on (0, 0, 0) in a.vtu: merging them would move a point and drop a cell.
  s.ids = {"1", "2", "3", "0"};
  putFile(d, "clash.vtu", piece(s));
  expectRefused(putFile(d, "c.pvtu", index({"a.vtu", "clash.vtu"})),
                {"clash.vtu: point 3 has global id 0", "point 0 of", "a.vtu", "other coordinates", "coinciding"});
  // Within one piece too.
  PieceSpec w = first();
  w.ids = {"0", "1", "1", "3"};
  putFile(d, "self.vtu", piece(w));
  expectRefused(putFile(d, "w.pvtu", index({"self.vtu", "b.vtu"})), {"self.vtu", "global id 1"});
  // Some pieces with ids, others without.
  PieceSpec no = second();
  no.withIds = false;
  putFile(d, "noids.vtu", piece(no));
  for (auto& m : {pvtuError(putFile(d, "x.pvtu", index({"a.vtu", "noids.vtu"}))), shareError(d + "/x.pvtu", 2)})
    EXPECT_NE(m.find("global point ids"), std::string::npos) << m;
}

namespace {
std::string pvd(const std::vector<std::string>& entries) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\"><Collection>\n";
  for (auto& e : entries) s += "<DataSet " + e + "/>\n";
  return s + "</Collection></VTKFile>\n";
}
std::string pvdError(const std::string& path) {
  try {
    readPvdFiles(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
// Reads a series as `tetvr render` does on P ranks; the first error, or "".
std::string seriesError(const std::vector<std::string>& files, int P, const std::string& field = "") {
  std::vector<std::string> msgs(static_cast<size_t>(P));
  comm::LocalGroup::run(P, [&](Transport& t) {
    try {
      ReadOptions o;
      o.tetrahedralize.field = field;
      SeriesReader r(o, t);
      for (auto& f : files) r.read(f);
    } catch (const InputError& e) {
      msgs[size_t(t.rank())] = e.what();
    }
  });
  for (auto& m : msgs) EXPECT_EQ(m, msgs[0]) << "every rank fails alike";
  return msgs[0];
}
}  // namespace

TEST(Series, TimestepsAreNumbersAndSorted) {
  const std::string d = folder();
  auto files = readPvdFiles(putFile(d, "u.pvd", pvd({"timestep=\"2\" file=\"c.vtu\"", "timestep=\" 0.5 \" file=\"a.vtu\"",
                                                  "timestep=\"1e0\" file=\"b.vtu\""})));
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(fs::path(files[0]).filename(), "a.vtu");  // sorted by time, as ParaView plays them
  EXPECT_EQ(fs::path(files[1]).filename(), "b.vtu");
  EXPECT_EQ(fs::path(files[2]).filename(), "c.vtu");
  files = readPvdFiles(putFile(d, "none.pvd", pvd({"file=\"z.vtu\"", "file=\"y.vtu\""})));
  EXPECT_EQ(fs::path(files[0]).filename(), "z.vtu");  // no timesteps: document order
  const std::string bad = pvdError(putFile(d, "abc.pvd", pvd({"timestep=\"0\" file=\"a.vtu\"", "timestep=\"abc\" file=\"b.vtu\""})));
  EXPECT_NE(bad.find("abc.pvd"), std::string::npos) << bad;
  EXPECT_NE(bad.find("'abc': not a number"), std::string::npos) << bad;
  EXPECT_EQ(bad.find("several"), std::string::npos) << "not the old 'several parts at time step 0': " << bad;
  for (const char* v : {"nan", "NaN", "inf", "-inf", "1e999"}) {
    const std::string m = pvdError(putFile(d, "nan.pvd", pvd({"timestep=\"0\" file=\"a.vtu\"", std::string("timestep=\"") + v + "\" file=\"b.vtu\""})));
    EXPECT_NE(m.find("not a finite number"), std::string::npos) << v << ": " << m;
  }
  EXPECT_NE(pvdError(putFile(d, "mixed.pvd", pvd({"timestep=\"0\" file=\"a.vtu\"", "file=\"b.vtu\""}))).find("every one a timestep"),
            std::string::npos);
  const std::string same = pvdError(putFile(d, "same.pvd", pvd({"timestep=\"1\" file=\"a.vtu\"", "timestep=\"1.0\" file=\"b.vtu\""})));
  EXPECT_NE(same.find("several data sets at time step 1"), std::string::npos) << same;
}

TEST(Series, EveryStepHoldsTheFirstStepsMeshAndField) {
  const std::string d = folder();
  const std::string s0 = putFile(d, "s0.vtu", piece(first()));
  PieceSpec s = first();
  s.temp = "3 2 1 0";
  const std::string s1 = putFile(d, "s1.vtu", piece(s));
  for (int P : {1, 2}) EXPECT_EQ(seriesError({s0, s1, s0}, P), "") << P;
  // A step lacking the field (the first step's default field 'temp').
  PieceSpec other = first();
  other.tempName = "pressure";
  const std::string nf = putFile(d, "nofield.vtu", piece(other));
  std::string m = seriesError({s0, nf}, 1);
  EXPECT_NE(m.find("time step 1"), std::string::npos) << m;
  EXPECT_NE(m.find("nofield.vtu"), std::string::npos) << m;
  EXPECT_NE(m.find("'temp'"), std::string::npos) << m;
  // Points moved, or reordered (the same tet with points 0 and 1 swapped), or another point count.
  PieceSpec moved = first();
  moved.points[1] = {1.5, 0, 0};
  PieceSpec reordered = first();
  std::swap(reordered.points[0], reordered.points[1]);
  reordered.ids = {"1", "0", "2", "3"};
  for (auto& [name, spec, want] : std::vector<std::tuple<std::string, PieceSpec, std::string>>{
           {"moved.vtu", moved, "moved or in another order"}, {"reordered.vtu", reordered, "moved or in another order"}}) {
    spec.withIds = false;  // a plain file: values go by point index
    const std::string f = putFile(d, name, piece(spec));
    m = seriesError({s0, f}, 2);
    EXPECT_NE(m.find(name), std::string::npos) << m;
    EXPECT_NE(m.find("s0.vtu"), std::string::npos) << m;
    EXPECT_NE(m.find(want), std::string::npos) << m;
  }
  // .pvtu steps whose pieces come in another order (each read by another rank at np2).
  PieceSpec b = second();
  putFile(d, "a.vtu", piece(first()));
  putFile(d, "b.vtu", piece(b));
  const std::string ab = putFile(d, "ab.pvtu", index({"a.vtu", "b.vtu"}));
  const std::string ba = putFile(d, "ba.pvtu", index({"b.vtu", "a.vtu"}));
  for (int P : {1, 2}) {
    EXPECT_EQ(seriesError({ab, ab}, P), "") << P;
    m = seriesError({ab, ba}, P);
    EXPECT_NE(m.find("ba.pvtu"), std::string::npos) << P << ": " << m;
    EXPECT_NE(m.find("does not hold the mesh of the first step"), std::string::npos) << P << ": " << m;
  }
  // A step with more points.
  PieceSpec extra = first();
  extra.points.push_back({5, 5, 5});
  extra.ids.push_back("9");
  extra.temp += " 4";
  extra.withVel = false;
  PieceSpec base = first();
  base.withVel = false;
  m = seriesError({putFile(d, "base.vtu", piece(base)), putFile(d, "extra.vtu", piece(extra))}, 1);
  EXPECT_NE(m.find("5 points here, 4 in the first step"), std::string::npos) << m;
}
