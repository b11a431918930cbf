// tetvr split MESH --pieces N --out X.pvtu: a mesh as N piece files for
// parallel reading (every rank then reads only its own pieces).
#include <algorithm>
#include <iostream>

#include "commands.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/mesh_share.hpp"
#include "tetvr/output_guard.hpp"

namespace tetvr::cli {

void addSplit(CLI::App& app) {
  auto* cmd = app.add_subcommand("split", "Write a mesh as N pieces and a .pvtu that lists them");
  struct Opts {
    std::string mesh, q, out, mode = "slabs";
    int pieces = 4;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("mesh", o->mesh, "Mesh file (.vtk, .vtu, .pvtu, .off)")->required();
  cmd->add_option("--q", o->q, "PLOT3D solution file for a PLOT3D grid given as the mesh");
  cmd->add_option("--pieces", o->pieces, "Number of pieces")->capture_default_str();
  cmd->add_option("--out", o->out, "Output .pvtu (pieces beside it as NAME_<i>.vtu)")->required();
  cmd->add_option("--mode", o->mode, "slabs (along the longest axis) or round-robin")->capture_default_str();
  cmd->callback([o] {
    if (o->pieces < 1) throw InputError("--pieces must be at least 1");
    if (o->mode != "slabs" && o->mode != "round-robin") throw InputError("--mode '" + o->mode + "': expected slabs or round-robin");
    if (o->out.size() < 5 || o->out.substr(o->out.size() - 5) != ".pvtu") throw InputError("--out must name a .pvtu file");
    // Neither the index nor a piece may overwrite the input (or its pieces).
    std::vector<std::string> inputs = inputFilesOf({o->mesh});
    if (!o->q.empty()) inputs.push_back(o->q);
    OutputGuard guard(inputs);
    guard.check("--out", o->out);
    UnstructuredGrid g = o->q.empty() ? readMesh(o->mesh) : readPlot3d(o->mesh, o->q);
    if (size_t(o->pieces) > std::max<size_t>(g.cellCount(), 1))
      throw InputError("--pieces " + std::to_string(o->pieces) + ": more pieces than the " + std::to_string(g.cellCount()) +
                       " cells of " + o->mesh);
    for (const std::string& f : pvtuPieceFiles(o->out, o->pieces)) guard.check("--out (its piece)", f);
    writePvtu(o->out, g, o->pieces, o->mode == "slabs" ? SplitMode::Slabs : SplitMode::RoundRobin);
    std::cerr << "tetvr: wrote " << o->out << " (" << o->pieces << " pieces, " << g.cellCount() << " cells)\n";
  });
}

}  // namespace tetvr::cli
