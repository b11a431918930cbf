// tetvr render MESH: one or several views, on one process or under mpiexec.
// Rank 0 reads the mesh and scatters it round robin; every rank renders;
// rank 0 writes the images and the stats.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "comm/communicator.hpp"
#include "commands.hpp"
#include "render/image_partition.hpp"
#include "stats/frame_report.hpp"
#include "tetvr/renderer.hpp"

namespace tetvr::cli {

void parseSize(const std::string& s, int& w, int& h) {
  auto x = s.find_first_of("xX");
  try {
    if (x == std::string::npos) throw 0;
    size_t a = 0, b = 0;
    w = std::stoi(s.substr(0, x), &a);
    h = std::stoi(s.substr(x + 1), &b);
    if (a != x || b != s.size() - x - 1) throw 0;
  } catch (...) {
    throw InputError("--size '" + s + "': expected WxH, e.g. 512x512");
  }
  if (w < 1 || h < 1 || w > 32768 || h > 32768) throw InputError("--size " + s + ": each side must lie in [1, 32768]");
}

namespace {

std::string frameName(const std::string& path, int frame, int frames) {
  if (frames <= 1 || path.empty()) return path;
  char num[16];
  std::snprintf(num, sizeof num, "_%03d", frame);
  auto dot = path.find_last_of('.');
  auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + num;
  return path.substr(0, dot) + num + path.substr(dot);
}

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// Rotates the camera about the focal point around the view-up axis.
Camera orbit(const Camera& c, double angle) {
  Vec3 axis = normalize(c.viewUp), d = c.position - c.focalPoint;
  double cs = std::cos(angle), sn = std::sin(angle);
  Vec3 r = cs * d + sn * cross(axis, d) + (dot(axis, d) * (1 - cs)) * axis;
  Camera o = c;
  o.position = c.focalPoint + r;
  return o;
}

}  // namespace

void addRender(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Render a mesh to images (run under mpiexec for P ranks)");
  struct Opts {
    std::string mesh, field, tf, camera, view = "iso", size = "512x512", out = "tetvr.png", raw, stats;
    std::string interleave = "scanline";
    double zoom = 1.0, early = 0.999999, debugDelay = 0;
    bool parallel = false, mergePoints = false, tfRescale = false, table = true;
    int regions = 64, depth = -1, buffers = 2, poll = 16, sync = 1000, orbit = 0;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("mesh", o->mesh, "Mesh file (.vtk, .vtu, .off)")->required();
  cmd->add_option("--field", o->field, "Point or cell array to render (default: the first point array)");
  cmd->add_flag("--merge-points", o->mergePoints, "Merge coincident points (makes seams interior)");
  cmd->add_option("--tf", o->tf, "Transfer function JSON (tetvr or ParaView preset format)");
  cmd->add_flag("--tf-rescale", o->tfRescale, "Map the transfer function's own range onto the field's range");
  cmd->add_option("--camera", o->camera, "Camera JSON (VTK conventions)");
  cmd->add_option("--view", o->view, "View preset(s), comma-separated: +x -x +y -y +z -z iso")->capture_default_str();
  cmd->add_option("--orbit", o->orbit, "Render N frames orbiting the scene about the view-up axis");
  cmd->add_option("--zoom", o->zoom, "Magnify about the focal point")->capture_default_str();
  cmd->add_flag("--parallel", o->parallel, "Orthographic projection for view presets");
  cmd->add_option("--size", o->size, "Image size WxH")->capture_default_str();
  cmd->add_option("--out", o->out, "PNG output (composited over the background); frames get _NNN")->capture_default_str();
  cmd->add_option("--raw", o->raw, "NPY output: float32 (H, W, 4) premultiplied RGBA of the volume alone");
  cmd->add_option("--stats", o->stats, "Stats JSON output");
  cmd->add_option("--regions", o->regions, "k-d tree regions")->capture_default_str();
  cmd->add_option("--interleave", o->interleave, "Image partition over ranks: scanline or pixel")->capture_default_str();
  cmd->add_option("--buffer-depth", o->depth, "Segments per message buffer (default: 4000 / P, within [64, 4000])");
  cmd->add_option("--buffers", o->buffers, "Message buffers per destination")->capture_default_str();
  cmd->add_option("--poll-interval", o->poll, "Cells scan-converted between polls for arrived buffers")->capture_default_str();
  cmd->add_option("--sync-interval", o->sync,
                  "Cells per rank between checkpoints that keep the ranks in step (0: none)")
      ->capture_default_str();
  cmd->add_option("--early-termination", o->early,
                  "Opacity at which a run hides what lies behind it (1 disables; max error 1 - value)")
      ->capture_default_str();
  cmd->add_flag("!--no-table", o->table, "Do not print the per-component time table at the end");
  cmd->add_option("--debug-delay-us", o->debugDelay, "Testing: random delays up to this many us in sends and receives");
  cmd->callback([o] {
    // Settings are checked on every rank alike, before any communication.
    int W, H;
    parseSize(o->size, W, H);
    render::parseInterleave(o->interleave);
    if (!(o->early > 0 && o->early <= 1)) throw InputError("--early-termination must lie in (0, 1]");
    if (o->regions < 1) throw InputError("--regions must be at least 1");
    if (o->depth != -1 && o->depth < 1) throw InputError("--buffer-depth must be at least 1");
    if (o->buffers < 1) throw InputError("--buffers must be at least 1");
    if (o->poll < 1) throw InputError("--poll-interval must be at least 1");
    if (o->sync < 0) throw InputError("--sync-interval must not be negative");
    if (o->orbit < 0) throw InputError("--orbit must not be negative");
    auto views = splitList(o->view);
    if (o->camera.empty())
      for (auto& v : views)
        if (!isViewPreset(v)) throw InputError("unknown view '" + v + "' (expected +x, -x, +y, -y, +z, -z or iso)");

    comm::Communicator comm;
    const bool root = comm.rank() == 0;
    TetMesh global;
    TetrahedralizeReport rep;
    comm::rootOrFail(comm, [&] {
      global = loadTetMesh(o->mesh, TetrahedralizeOptions{o->field, o->mergePoints}, &rep);
      if (rep.fieldFromCells)
        std::cerr << "tetvr: note: cell array '" << rep.field << "' converted to point data by averaging\n";
      if (rep.fieldIsMagnitude) std::cerr << "tetvr: note: vector array '" << rep.field << "' rendered as its magnitude\n";
    });
    size_t cells = global.cells.size();
    comm::DistributionReport dist;
    TetMesh local = comm::distributeMesh(&global, comm, &dist);
    RenderOptions ropt;
    ropt.width = W, ropt.height = H, ropt.regions = o->regions, ropt.earlyTermination = o->early;
    ropt.interleave = o->interleave, ropt.bufferDepth = o->depth > 0 ? o->depth : 0, ropt.buffers = o->buffers;
    ropt.pollInterval = o->poll, ropt.syncInterval = o->sync, ropt.debugDelayUs = o->debugDelay;
    double tSetup = comm.wtime();
    Renderer renderer(std::move(local), ropt, &comm);
    tSetup = comm.wtime() - tSetup;
    Bounds b = renderer.bounds();
    double smin = renderer.mesh().scalarMin, smax = renderer.mesh().scalarMax;

    TransferFunction tf;
    Camera base;
    comm::rootOrFail(comm, [&] {
      tf = o->tf.empty() ? defaultTransferFunction(smin, smax, b.diagonal()) : loadTransferFunction(o->tf);
      if (!o->camera.empty()) base = loadCamera(o->camera);
    });
    // Every rank needs the same TF and cameras: rank 0 parsed them; share as JSON.
    std::string tfj = comm.broadcastString(root ? tf.toJson().dump() : "", 0);
    tf = parseTransferFunction(tfj, "transfer function");
    if (o->tfRescale) tf.rescale(smin, smax);
    if (tf.unitDistance <= 0) tf.unitDistance = b.diagonal() / 10.0;
    std::vector<Camera> cams;
    if (!o->camera.empty()) {
      base = parseCamera(comm.broadcastString(root ? base.toJson().dump() : "", 0), "camera");
      cams.push_back(base);
    } else {
      for (auto& v : views) cams.push_back(presetCamera(v, b, o->parallel, double(W) / H));
    }
    for (auto& c : cams)
      if (o->zoom != 1.0) c.zoom(o->zoom);
    if (o->orbit > 0) {
      Camera start = cams.front();
      cams.clear();
      for (int f = 0; f < o->orbit; ++f) cams.push_back(orbit(start, 2 * M_PI * f / o->orbit));
    }

    nlohmann::json frames = nlohmann::json::array();
    std::vector<std::vector<FrameStats>> allStats;
    double total = 0;
    const bool tty = root && isatty(2);
    for (size_t f = 0; f < cams.size(); ++f) {
      FrameStats st;
      Image img = renderer.render(cams[f], tf, &st);
      // Every rank's components and counters, gathered on rank 0.
      double packed[stats::kPackedFrameStats] = {};
      stats::packFrameStats(st, packed);
      auto all = comm.gather(packed, 0);
      if (root) {
        int n = int(cams.size());
        if (!o->out.empty()) writePng(frameName(o->out, int(f), n), img, tf.background);
        if (!o->raw.empty()) writeNpy(frameName(o->raw, int(f), n), img);
        std::vector<FrameStats> ranks;
        nlohmann::json rj = nlohmann::json::array();
        double wall = 0;
        for (int r = 0; r < comm.size(); ++r) {
          ranks.push_back(stats::unpackFrameStats(&all[size_t(r) * stats::kPackedFrameStats]));
          rj.push_back(stats::frameStatsJson(ranks.back(), r));
          wall = std::max(wall, ranks.back().seconds);
        }
        total += wall;
        allStats.push_back(ranks);
        frames.push_back({{"frame", f}, {"camera", cams[f].toJson()}, {"time_s", wall},
                          {"segments", st.totalSegments}, {"segments_sent", st.totalSent},
                          {"segments_received", st.totalReceived}, {"peak_unmerged_runs_max", st.maxPeakRuns},
                          {"ranks", rj}});
        if (tty)
          std::cerr << "\rtetvr: frame " << f + 1 << "/" << cams.size() << ", " << double(f + 1) / total
                    << " frames/s, " << double(cams.size() - f - 1) * total / double(f + 1) << " s left   " << std::flush;
      }
    }
    if (tty) std::cerr << "\n";
    char host[256] = "";
    gethostname(host, sizeof host - 1);
    double hh = double(std::hash<std::string>{}(host) % (uint64_t(1) << 52));
    auto hostHashes = comm.gather(std::span<const double>(&hh, 1), 0);
    std::sort(hostHashes.begin(), hostHashes.end());
    size_t hosts = size_t(std::unique(hostHashes.begin(), hostHashes.end()) - hostHashes.begin());
    if (root && !o->stats.empty()) {
      nlohmann::json j;
      j["schema"] = "tetvr-stats/1";
      j["mesh"] = o->mesh;
      j["field"] = rep.field;
      j["cells"] = cells;
      j["input_cells"] = rep.inputCells;
      j["skipped_cells"] = {{"zero_volume", rep.zeroVolume}, {"lower_dimensional", rep.lowerDimensional}};
      j["inverted_cells"] = rep.inverted;
      j["merged_points"] = rep.mergedPoints;
      j["settings"] = {{"image", {W, H}}, {"regions", o->regions}, {"interleave", o->interleave},
                       {"buffer_depth", o->depth > 0 ? o->depth : std::clamp(4000 / comm.size(), 64, 4000)}, {"buffers", o->buffers}, {"poll_interval", o->poll}, {"sync_interval", o->sync},
                       {"early_termination", o->early}};
      j["machine"] = {{"ranks", comm.size()}, {"hosts", hosts}, {"host", host}, {"mpi", comm::mpiLibraryVersion()},
                      {"cpu", cpuModel()}};
      j["distribution"] = {{"bytes_sent_by_rank0", dist.bytesSentTotal}, {"seconds", dist.seconds},
                           {"bytes_per_cell", cells ? double(dist.bytesSentTotal + dist.bytesReceived) / double(cells) : 0}};
      j["setup_s"] = tSetup;
      j["transfer_function"] = tf.toJson();
      j["frames"] = frames;
      j["time_s"] = total;
      j["peak_memory_bytes_rank0"] = peakResidentBytes();
      std::ofstream out(o->stats);
      if (!out) throw InputError(o->stats + ": cannot write stats");
      out << j.dump(2) << "\n";
    }
    if (root) {
      if (o->table) std::cerr << stats::breakdownTable(allStats);
      std::cerr << "tetvr: " << cells << " cells on " << comm.size() << " rank(s), " << cams.size() << " frame(s), "
                << total / double(cams.size()) << " s per frame\n";
    }
  });
}

}  // namespace tetvr::cli
