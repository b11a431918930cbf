// The CLI end to end: render, info, generate, diff; bad input gives a clear
// message naming the file and a non-zero exit, never a crash.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <fstream>
#include <sstream>

#include "tetvr/image.hpp"
#include "test_util.hpp"

namespace {

struct Run {
  int code;
  std::string out;
};

Run run(const std::string& args) {
  static int calls = 0;
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  std::string log = tetvr::test::outputPath(std::string("cli.") + info->name() + "." + std::to_string(++calls) + ".log");
  int st = std::system((std::string(TETVR_CLI) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), ss.str()};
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
      {"info " + write("cli.xyz", "1"), "unknown mesh format"},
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
