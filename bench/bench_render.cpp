// Benchmark: renders a mesh from the six axis views and prints the median frame
// time, the mean over the views, segments per second and peak memory, with the
// machine. Usage: tetvr_bench_render MESH [WxH] [repeats] [field]
#include <sys/utsname.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <thread>

#include "tetvr/renderer.hpp"
#include "tetvr/stats.hpp"

using namespace tetvr;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: " << argv[0] << " MESH [WxH] [repeats] [field]\n";
    return 2;
  }
  std::string path = argv[1];
  int W = 400, H = 400, reps = 3;
  if (argc > 2) std::sscanf(argv[2], "%dx%d", &W, &H);
  if (argc > 3) reps = std::atoi(argv[3]);
  std::string field = argc > 4 ? argv[4] : "";
  utsname u;
  uname(&u);
  std::cout << "machine: " << cpuModel() << ", " << std::thread::hardware_concurrency() << " hw threads, " << u.sysname
            << " " << u.release << "\n";
  auto t0 = std::chrono::steady_clock::now();
  TetMesh mesh = loadTetMesh(path, {field, false});
  double load = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Bounds b = mesh.bounds();
  TransferFunction tf = defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal());
  size_t cells = mesh.cells.size();
  RenderOptions opt;
  opt.width = W, opt.height = H;
  t0 = std::chrono::steady_clock::now();
  Renderer r(std::move(mesh), opt);
  double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "mesh: " << path << " (" << cells << " tets), image " << W << "x" << H << ", load " << load
            << " s, k-d tree " << setup << " s\n";
  std::vector<double> all;
  double meanSum = 0;
  uint64_t segs = 0;
  double segTime = 0;
  for (const char* v : {"+x", "-x", "+y", "-y", "+z", "-z"}) {
    Camera cam = presetCamera(v, b, false, double(W) / H);
    std::vector<double> t;
    FrameStats st;
    for (int i = 0; i < reps; ++i) {
      r.render(cam, tf, &st);
      t.push_back(st.seconds);
      all.push_back(st.seconds);
      segs += st.segments;
      segTime += st.seconds;
    }
    std::sort(t.begin(), t.end());
    meanSum += t[t.size() / 2];
    std::cout << "  view " << v << ": median " << t[t.size() / 2] << " s, " << st.segments << " segments, "
              << st.merges << " merges, peak runs " << st.peakRuns << "\n";
  }
  std::sort(all.begin(), all.end());
  std::cout << "median frame " << all[all.size() / 2] << " s; mean over the six views " << meanSum / 6 << " s; "
            << double(segs) / segTime / 1e6 << " M segments/s; peak memory " << peakResidentBytes() / 1048576.0
            << " MiB (" << double(peakResidentBytes()) / double(cells) << " B/cell)\n";
}
