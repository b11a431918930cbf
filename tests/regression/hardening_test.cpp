// The CLI against hostile files and paths (issue 26): special files for every
// reader never hang it, outputs never overwrite an input (by any route to the
// file), misleading errors are gone, and memory does not grow with frames.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_util.hpp"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code;
  std::string out;
  long maxRssKb;  // the child's peak resident set (getrusage of the waited child)
  // This process's resident set when it forked the child: Linux carries the
  // forked copy's peak into the child's ru_maxrss across exec, so maxRssKb
  // may exceed the CLI's own peak by up to this (it grows with the tests run
  // before in this process).
  long forkRssKb;
};

long residentKb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

// Runs the CLI with `args` (words, no shell) under an alarm of `limit` s
// (a hang is reported as exit 124, never a stuck test).
CliRun run(const std::vector<std::string>& args, unsigned limit = 60) {
  static int calls = 0;
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const std::string log = tetvr::test::outputPath(std::string("hardening.") + info->name() + "." + std::to_string(++calls) + ".log");
  const long forkRss = residentKb();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::alarm(limit);
    std::vector<std::string> words = {TETVR_CLI};
    words.insert(words.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int st = 0;
  struct rusage ru {};
  ::wait4(pid, &st, 0, &ru);
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : WTERMSIG(st) == SIGALRM ? 124 : 128 + WTERMSIG(st);
  return {code, ss.str(), ru.ru_maxrss, forkRss};
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string folder() { return tetvr::test::testFolder("hardening"); }

using tetvr::test::putFile;

const char* kTet =
    "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\"><UnstructuredGrid>\n"
    "<Piece NumberOfPoints=\"4\" NumberOfCells=\"1\">\n"
    "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>\n"
    "<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2 3</DataArray>\n"
    "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">4</DataArray>\n"
    "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">10</DataArray></Cells>\n"
    "<PointData><DataArray type=\"Float64\" Name=\"temp\" format=\"ascii\">0 1 2 3</DataArray></PointData>\n"
    "</Piece></UnstructuredGrid></VTKFile>\n";

std::string pvtu(const std::vector<std::string>& pieces) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid><PPointData/>\n";
  for (auto& p : pieces) s += "<Piece Source=\"" + p + "\"/>\n";
  return s + "</PUnstructuredGrid></VTKFile>\n";
}
std::string pvd(const std::vector<std::string>& files) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\"><Collection>\n";
  for (size_t i = 0; i < files.size(); ++i) s += "<DataSet timestep=\"" + std::to_string(i) + "\" file=\"" + files[i] + "\"/>\n";
  return s + "</Collection></VTKFile>\n";
}

void expectRefused(const CliRun& r, int code, const std::vector<std::string>& what, const std::string& label) {
  EXPECT_EQ(r.code, code) << label << "\n" << r.out;
  for (auto& w : what) EXPECT_NE(r.out.find(w), std::string::npos) << label << ": lacks '" << w << "'\n" << r.out;
}

}  // namespace

// Every reader the CLI reaches, given a FIFO (no writer: open() would block
// forever) or a device: a clear error naming the file, exit 2, no hang.
TEST(Hardening, SpecialFilesForEveryReader) {
  const std::string d = folder();
  const std::string tet = putFile(d, "tet.vtu", kTet);
  for (const char* name : {"fifo.vtu", "fifo.vtk", "fifo.off", "fifo.pvtu", "fifo.pvd", "fifo.json", "fifo.npy"})
    ASSERT_EQ(::mkfifo((d + "/" + name).c_str(), 0644), 0) << name;
  fs::create_symlink("/dev/zero", d + "/zero.vtu");
  putFile(d, "fifo_piece.pvtu", pvtu({"tet.vtu", "fifo.vtu"}));
  putFile(d, "zero_piece.pvtu", pvtu({"tet.vtu", "zero.vtu"}));
  putFile(d, "fifo_step.pvd", pvd({"tet.vtu", "fifo.vtu"}));
  putFile(d, "fifo_index.pvd", pvd({"tet.vtu", "fifo.pvtu"}));
  const std::vector<std::string> o = {"--size", "8x8", "--out", "", "--no-table"};
  auto render = [&](std::vector<std::string> a) {
    a.insert(a.begin(), "render");
    a.insert(a.end(), o.begin(), o.end());
    return a;
  };
  struct Case {
    std::vector<std::string> args;
    std::string file, kind;
  };
  const std::vector<Case> cases = {
      {render({d + "/fifo.vtu"}), "fifo.vtu", "a FIFO"},
      {render({d + "/fifo.vtk"}), "fifo.vtk", "a FIFO"},
      {{"info", d + "/fifo.off"}, "fifo.off", "a FIFO"},
      {{"info", d + "/fifo.vtu"}, "fifo.vtu", "a FIFO"},
      {render({d + "/fifo.pvtu"}), "fifo.pvtu", "a FIFO"},
      {{"info", d + "/fifo.pvtu"}, "fifo.pvtu", "a FIFO"},
      {render({d + "/fifo_piece.pvtu"}), "fifo.vtu", "a FIFO"},
      {{"info", d + "/fifo_piece.pvtu"}, "fifo.vtu", "a FIFO"},
      {render({d + "/zero_piece.pvtu"}), "zero.vtu", "a character device"},
      {{"info", d + "/zero_piece.pvtu"}, "zero.vtu", "a character device"},
      {render({d + "/fifo.pvd"}), "fifo.pvd", "a FIFO"},
      {render({d + "/fifo_step.pvd"}), "fifo.vtu", "a FIFO"},
      {render({d + "/fifo_index.pvd"}), "fifo.pvtu", "a FIFO"},
      {render({tet, "--tf", d + "/fifo.json"}), "fifo.json", "a FIFO"},
      {render({tet, "--camera", d + "/fifo.json"}), "fifo.json", "a FIFO"},
      {{"diff", d + "/fifo.npy", d + "/fifo.npy"}, "fifo.npy", "a FIFO"},
      {{"split", d + "/fifo.vtu", "--pieces", "2", "--out", d + "/s.pvtu"}, "fifo.vtu", "a FIFO"},
      {render({d}), d, "a directory"},
  };
  for (const Case& c : cases) {
    std::string label;
    for (auto& a : c.args) label += a + " ";
    const CliRun r = run(c.args);
    EXPECT_NE(r.code, 124) << label << ": hangs";
    expectRefused(r, 2, {c.file, c.kind}, label);
    if (c.kind != "a directory") {
      EXPECT_NE(r.out.find("not a regular file"), std::string::npos) << label << "\n" << r.out;
    }
  }
}

// No command overwrites one of its inputs or their pieces and steps, by
// another spelling, a symlink, a hard link or a numbered frame name.
TEST(Hardening, NoWriterOverwritesAnInput) {
  const std::string d = folder();
  const std::string mesh = tetvr::test::outputPath("hardening_wing.vtu");
  if (!fs::exists(mesh)) {
    ASSERT_EQ(run({"generate", "wing", "--cells", "2000", "--out", mesh}).code, 0);
  }
  fs::copy_file(mesh, d + "/w.vtu");
  ASSERT_EQ(run({"split", d + "/w.vtu", "--pieces", "3", "--out", d + "/w.pvtu"}).code, 0);
  fs::copy_file(d + "/w.vtu", d + "/f_001.vtu");
  putFile(d, "s.pvd", pvd({"w_0.vtu", "w_0.vtu"}));
  fs::create_symlink("w_2.vtu", d + "/link.npy");
  fs::create_hard_link(d + "/w_1.vtu", d + "/hard.png");
  fs::create_symlink("w_1.vtu", d + "/link_piece.pvtu");
  std::map<std::string, std::string> before;
  for (auto& e : fs::directory_iterator(d)) before[e.path().string()] = slurp(e.path().string());
  const std::vector<std::string> o = {"--size", "8x8", "--no-table"};
  auto with = [&](std::vector<std::string> a) {
    a.insert(a.end(), o.begin(), o.end());
    return a;
  };
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {with({"render", d + "/w.pvtu", "--out", d + "/w_1.vtu"}), "is an input of this run"},
      {with({"render", d + "/w.pvtu", "--out", "", "--raw", d + "/link.npy"}), "the same file as '" + d + "/w_2.vtu'"},
      {with({"render", d + "/w.pvtu", "--out", d + "/hard.png"}), "the same file as '" + d + "/w_1.vtu'"},
      {with({"render", d + "/w.pvtu", "--out", "", "--stats", d + "/./w_0.vtu"}), "is an input of this run"},
      // Numbered frames: --out f.vtu writes f_000.vtu, f_001.vtu (the input), refused before any frame.
      {with({"render", d + "/f_001.vtu", "--view", "+x,-x", "--out", d + "/f.vtu"}), "f_001.vtu' is an input"},
      {with({"render", d + "/s.pvd", "--out", d + "/w.vtu"}), "w_000.vtu"},  // frame w_000.vtu is not an input: allowed
      {{"split", d + "/w.pvtu", "--pieces", "2", "--out", d + "/w.pvtu"}, "is an input of this run"},
      {{"split", d + "/w_0.vtu", "--pieces", "2", "--out", d + "/w.pvtu"}, "is an input of this run"},
      {{"split", d + "/w.pvtu", "--pieces", "2", "--out", d + "/link_piece.pvtu"}, "the same file as '" + d + "/w_1.vtu'"},
      {{"diff", d + "/a.npy", d + "/a.npy", "--out", d + "/a.npy"}, "is an input of this run"},
  };
  ASSERT_EQ(run(with({"render", d + "/w.vtu", "--out", "", "--raw", d + "/a.npy"})).code, 0);
  before[d + "/a.npy"] = slurp(d + "/a.npy");
  for (const Case& c : cases) {
    std::string label;
    for (auto& a : c.args) label += a + " ";
    const CliRun r = run(c.args);
    if (c.expect == "w_000.vtu") {
      EXPECT_EQ(r.code, 0) << label << "\n" << r.out;
      continue;
    }
    expectRefused(r, 2, {c.expect, "refusing to overwrite"}, label);
  }
  // plot: a chart's name (scaling.png) that is a hard link to the stats file read.
  ASSERT_EQ(run(with({"render", d + "/w.vtu", "--out", "", "--stats", d + "/plots_s.json"})).code, 0);
  fs::create_directories(d + "/plots");
  fs::create_hard_link(d + "/plots_s.json", d + "/plots/scaling.png");
  before[d + "/plots_s.json"] = slurp(d + "/plots_s.json");
  expectRefused(run({"plot", d + "/plots_s.json", "--out", d + "/plots"}), 2,
                {"scaling.png is an input of this run", "refusing to overwrite"}, "plot");
  expectRefused(run({"plot", d + "/plots_s.json", "--out", d + "/plots_s.json"}), 2, {"is an input of this run"}, "plot");
  for (auto& [path, bytes] : before) EXPECT_TRUE(slurp(path) == bytes) << path << " was overwritten";
}

// Misleading errors of issue 26, now with the true reason and exit code.
TEST(Hardening, TrueReasons) {
  const std::string d = folder();
  const std::string tet = putFile(d, "tet.vtu", kTet);
  // split to a missing folder: exit 4 (an output that cannot be written), with the OS reason.
  CliRun r = run({"split", tet, "--pieces", "1", "--out", d + "/no/such/folder/t.pvtu"});
  expectRefused(r, 4, {"no/such/folder/", "No such file or directory"}, "split to a missing folder");
  EXPECT_EQ(r.out.find("cannot write file"), std::string::npos) << r.out;
  // A non-numeric timestep names the value, not "several parts at time step 0".
  putFile(d, "abc.pvd", "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\"><Collection>\n"
                    "<DataSet timestep=\"0\" file=\"tet.vtu\"/><DataSet timestep=\"abc\" file=\"tet.vtu\"/>\n"
                    "</Collection></VTKFile>\n");
  r = run({"render", d + "/abc.pvd", "--size", "8x8", "--out", ""});
  expectRefused(r, 2, {"abc.pvd", "'abc': not a number"}, "non-numeric timestep");
  EXPECT_EQ(r.out.find("several"), std::string::npos) << r.out;
  // An empty piece (as writers emit for an empty partition) does not fail a valid .pvtu.
  putFile(d, "empty.vtu", "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid>"
                      "<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\"><Points><DataArray type=\"Float64\" "
                      "NumberOfComponents=\"3\" format=\"ascii\"></DataArray></Points><Cells>"
                      "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\"></DataArray>"
                      "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\"></DataArray>"
                      "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\"></DataArray></Cells>"
                      "</Piece></UnstructuredGrid></VTKFile>\n");
  putFile(d, "with_empty.pvtu", "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid>"
                            "<PPointData><PDataArray Name=\"temp\"/></PPointData>"
                            "<Piece Source=\"empty.vtu\"/><Piece Source=\"tet.vtu\"/></PUnstructuredGrid></VTKFile>\n");
  r = run({"render", d + "/with_empty.pvtu", "--size", "8x8", "--out", "", "--no-table"});
  EXPECT_EQ(r.code, 0) << r.out;
  // A .pvd that lists itself: a clear error, not an endless expansion.
  putFile(d, "self.pvd", "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\"><Collection>\n"
                     "<DataSet timestep=\"0\" file=\"tet.vtu\"/><DataSet timestep=\"1\" file=\"self.pvd\"/>\n"
                     "</Collection></VTKFile>\n");
  r = run({"render", d + "/self.pvd", "--size", "8x8", "--out", d + "/self.png", "--no-table"});
  expectRefused(r, 2, {"self.pvd", "unknown mesh format"}, "a .pvd listing itself");
  r = run({"info", d + "/with_empty.pvtu"});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("cells: 1"), std::string::npos) << r.out;
}

// 10,000 frames of an 8x8 image: the peak memory does not grow with the
// frames, without --stats (nothing per frame is kept) and with it (the
// frames stream to a temporary file). Before, every frame's stats stayed in
// memory: about 8 KB a frame, 78 MB over these 10,000.
TEST(Hardening, MemoryBoundedOverTenThousandFrames) {
  const std::string d = folder();
  const std::string mesh = tetvr::test::outputPath("hardening_small.vtu");
  if (!fs::exists(mesh)) {
    ASSERT_EQ(run({"generate", "wing", "--cells", "1000", "--out", mesh}).code, 0);
  }
  auto peak = [&](int frames, bool stats) {
    std::vector<std::string> a = {"render", mesh, "--size", "8x8", "--orbit", std::to_string(frames), "--out", "", "--no-table",
                                  "--threads", "1"};
    const std::string json = d + "/s" + std::to_string(frames) + ".json";
    if (stats) a.insert(a.end(), {"--stats", json});
    const CliRun r = run(a, 900);  // (7 s on an idle machine; a loaded one is slower)
    EXPECT_EQ(r.code, 0) << r.out;
    if (stats) {
      const nlohmann::json j = nlohmann::json::parse(slurp(json));
      EXPECT_EQ(j["frames"].size(), size_t(frames));
      EXPECT_EQ(j["frames"].back()["frame"], frames - 1);
      EXPECT_GT(j["peak_memory_bytes_rank0"].get<double>(), 0);
      // Both measure VmHWM: the child's, from the fork on, holds the forked
      // copy of this process as well (no more than its resident set then).
      const double inner = j["peak_memory_bytes_rank0"].get<double>() / 1024;
      EXPECT_GE(double(r.maxRssKb), inner - 2048) << "both measure VmHWM";
      EXPECT_LE(double(r.maxRssKb), std::max(inner, double(r.forkRssKb)) + 2048)
          << "both measure VmHWM (this process held " << r.forkRssKb << " KB at the fork)";
    }
    return double(r.maxRssKb) * 1024;
  };
  for (bool stats : {false, true}) {
    const double few = peak(100, stats), many = peak(10000, stats);
    EXPECT_LT(many - few, 4.0 * 1024 * 1024) << (stats ? "with" : "without") << " --stats: peak " << few / 1048576
                                             << " MiB at 100 frames, " << many / 1048576 << " MiB at 10,000";
  }
}
