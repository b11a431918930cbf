// The CLI end to end: render, info, generate, diff; bad input gives a clear
// message naming the file and a non-zero exit, never a crash.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "tetvr/image.hpp"
#include "test_util.hpp"

namespace {

struct Run {
  int code;
  std::string out;
};

// `env` goes before the command ("NAME=value ").
Run run(const std::string& args, const std::string& env = "") {
  static int calls = 0;
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  std::string log = tetvr::test::outputPath(std::string("cli.") + info->name() + "." + std::to_string(++calls) + ".log");
  int st = std::system((env + std::string(TETVR_CLI) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), ss.str()};
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string write(const std::string& name, const std::string& text) {
  std::string p = tetvr::test::outputPath(name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

}  // namespace

TEST(Cli, RenderInfoGenerateDiff) {
  std::string vtu = tetvr::test::outputPath("cli_wing.vtu");
  auto g = run("generate wing --cells 20000 --out " + vtu);
  ASSERT_EQ(g.code, 0) << g.out;
  auto i = run("info " + vtu);
  EXPECT_EQ(i.code, 0) << i.out;
  EXPECT_NE(i.out.find("point field 'mach'"), std::string::npos) << i.out;
  std::string a = tetvr::test::outputPath("cli_a.npy"), b = tetvr::test::outputPath("cli_b.npy");
  auto r = run("render " + vtu + " --size 64x48 --view +y --out " + tetvr::test::outputPath("cli.png") + " --raw " + a +
               " --stats " + tetvr::test::outputPath("cli.json"));
  ASSERT_EQ(r.code, 0) << r.out;
  tetvr::Image img = tetvr::readNpy(a);
  EXPECT_EQ(img.width, 64);
  EXPECT_EQ(img.height, 48);
  ASSERT_EQ(run("render " + vtu + " --size 64x48 --view +y --regions 3 --out '' --raw " + b).code, 0);
  auto d = run("diff " + a + " " + b + " --max-error 1e-5 --out " + tetvr::test::outputPath("cli_diff.png"));
  EXPECT_EQ(d.code, 0) << d.out;
  EXPECT_NE(d.out.find("psnr_db"), std::string::npos);
  ASSERT_EQ(run("render " + vtu + " --size 64x48 --view -z --out '' --raw " + b).code, 0);
  auto bad = run("diff " + a + " " + b + " --max-error 1e-5");
  EXPECT_NE(bad.code, 0) << "different views must exceed the threshold";
  EXPECT_EQ(run("render --help").code, 0);
}

TEST(Cli, BadInputFailsCleanly) {
  struct Case {
    std::string args, expect;
  };
  std::string missing = tetvr::test::outputPath("missing.vtk");
  std::string trunc = write("cli_trunc.vtk", "# vtk DataFile Version 3.0\nx\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 100 float\n\x01\x02");
  std::string nan = write("cli_nan.off", "4 1\n0 0 0 1\nnan 0 0 1\n0 1 0 1\n0 0 1 1\n0 1 2 3\n");
  std::string empty = write("cli_empty.off", "0 0\n");
  std::string flat = write("cli_flat.off", "4 1\n0 0 0 1\n1 0 0 1\n0 1 0 1\n1 1 0 1\n0 1 2 3\n");
  std::string tf = write("cli_tf.json", "{\"colors\": [[0, 2, 0, 0]]}");
  std::string ok = write("cli_ok.off", "4 1\n0 0 0 1\n1 0 0 2\n0 1 0 3\n0 0 1 4\n0 1 2 3\n");
  const Case cases[] = {
      {"render " + missing, "cannot open"},
      {"render " + trunc, "truncated"},
      {"render " + nan, "non-finite"},
      {"render " + empty, "no cells"},
      {"render " + flat, "nothing to render"},
      {"render " + ok + " --tf " + tf, "colour components"},
      {"render " + ok + " --size 0x10", "--size"},
      {"render " + ok + " --size 100000x100000", "--size"},
      {"render " + ok + " --field nope", "no point or cell array named 'nope'"},
      {"render " + ok + " --view sideways", "unknown view"},
      {"render " + ok + " --regions 0", "--regions"},
      {"info " + write("cli.unknown", "1"), "unknown mesh format"},  // (.xyz is PLOT3D now)
  };
  for (auto& c : cases) {
    auto r = run(c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_LT(r.code, 128) << c.args << ": crashed";
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.args << "\n" << r.out;
  }
  auto r = run("render " + ok + " --size 16x16 --out ''");
  EXPECT_EQ(r.code, 0) << r.out;
}

// The exit codes of docs/cli.md: 0 success and --help, 2 bad input or
// options, 4 an output that cannot be written; outputs never overwrite an
// input or each other, and a failed write leaves no file (nor a temporary).
TEST(Cli, ExitCodesAndSafeOutputs) {
  const std::string mesh = tetvr::test::dataPath("vtk_post_small/post.vtk");
  const std::string base = " --size 16x16 --no-table ";
  EXPECT_EQ(run("render --help").code, 0);
  ::Run r = run("render " + mesh + " --bogus-flag");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("render " + tetvr::test::outputPath("no_such_mesh.vtk") + base + "--out ''");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("no_such_mesh.vtk"), std::string::npos) << r.out;
  r = run("render " + mesh + base + "--out /dev/full");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("/dev/full"), std::string::npos) << r.out;
  r = run("render " + mesh + base + "--out '' --stats /dev/full");
  EXPECT_EQ(r.code, 4) << r.out;
  const std::string missing = tetvr::test::outputPath("no_such_folder") + "/x.png";
  r = run("render " + mesh + base + "--out " + missing);
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("x.png: cannot write"), std::string::npos) << r.out;
  // An output equal to an input (by another spelling) is refused; the input is untouched.
  const std::string copy = write("safe_input.vtk", slurp(mesh));
  const std::string before = slurp(copy);
  const std::string dir = copy.substr(0, copy.rfind('/'));
  r = run("render " + copy + base + "--out " + dir + "/./safe_input.vtk");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("is an input of this run"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(copy), before);
  // Two outputs on one path.
  const std::string same = tetvr::test::outputPath("same_output.npy");
  r = run("render " + mesh + base + "--out " + same + " --raw " + same);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("name the same file"), std::string::npos) << r.out;
  // A good run writes its file whole, by rename: no temporary is left beside it.
  const std::string png = tetvr::test::outputPath("safe_out.png");
  EXPECT_EQ(run("render " + mesh + base + "--out " + png).code, 0);
  EXPECT_TRUE(std::ifstream(png).good());
  for (const auto& e : std::filesystem::directory_iterator(png.substr(0, png.rfind('/'))))
    EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << e.path();
}

// Values beyond float range, paths that are not mesh files, sizes beyond memory.
TEST(Cli, HostileInputsGetClearErrors) {
  const std::string tet = "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";
  const std::string head = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n";
  auto expect = [](const ::Run& r, int code, const std::string& what) {
    EXPECT_EQ(r.code, code) << r.out;
    EXPECT_NE(r.out.find(what), std::string::npos) << "expected '" << what << "' in: " << r.out;
  };
  std::string bigPoint = tet;
  bigPoint.replace(bigPoint.find("1 0 0"), 1, "1e39");
  expect(run("render " + write("big_point.vtk", head + bigPoint) + " --out ''"), 2, "beyond float range (1e+39)");
  expect(run("render " + write("big_value.vtk", head + tet + "POINT_DATA 4\nSCALARS s double 1\nLOOKUP_TABLE default\n0 1 2 1e39\n") +
             " --out ''"),
         2, "out-of-range scalar");
  // A component count that multiplies into more values than the file holds.
  expect(run("render " + write("many_components.vtk", head + tet + "POINT_DATA 4\nSCALARS s double 200000\nLOOKUP_TABLE default\n0 1 2 3\n") +
             " --out ''"),
         2, "cannot fit in the rest of the file");
  const std::string post = tetvr::test::dataPath("vtk_post_small/post.vtk");
  expect(run("render " + post + " --out '' --tf " +
             write("big_tf.json", R"({"colors": [[0, 1, 1, 1], [1e308, 1, 0, 0]], "opacity": [[0, 0], [1, 1]]})")),
         2, "beyond the float range");
  // tetvr plot: one line naming the file, exit 2, no Python traceback.
  ::Run plot = run("plot " + write("not_stats.json", R"({"frames": [{"ranks": [{"x": 1}]}]})") + " --out " +
                   tetvr::test::outputPath("bad_plots"));
  EXPECT_EQ(plot.code, 2) << plot.out;
  EXPECT_NE(plot.out.find("not_stats.json: not a tetvr stats file"), std::string::npos) << plot.out;
  EXPECT_EQ(plot.out.find("Traceback"), std::string::npos) << plot.out;
  const std::string dir = tetvr::test::outputPath("a_folder.vtk");
  std::filesystem::create_directories(dir);
  expect(run("render " + dir + " --out ''"), 2, "is a directory");
  expect(run("render /dev/zero --out ''"), 2, "not a regular file");
  // A size whose image buffers exceed the machine's memory fails up front with the estimate.
  std::ifstream mi("/proc/meminfo");
  std::string k;
  size_t kb = 0, avail = 0;
  std::string unit;
  while (mi >> k >> kb >> unit)
    if (k == "MemAvailable:") avail = kb * 1024;
  if (avail && avail < (size_t(150) << 30)) expect(run("render " + post + " --size 32768x32768 --out ''"), 3, "32768x32768 image need about");
  // A mesh over the memory limit (TETVR_MEMORY_LIMIT, as a job's limit would
  // be): refused before its cells are dealt, with the estimate; a bad limit is bad input.
  expect(run("render " + post + " --size 16x16 --out ''", "TETVR_MEMORY_LIMIT=500000 "), 3, "8750 cells and a 16x16 image need about");
  expect(run("render " + post + " --size 16x16 --out ''", "TETVR_MEMORY_LIMIT=lots "), 2, "TETVR_MEMORY_LIMIT='lots'");
}
