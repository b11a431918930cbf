// tetvr generate wing --cells N --out F.vtu
#include <iostream>

#include "commands.hpp"
#include "tetvr/generate.hpp"

namespace tetvr::cli {

void addGenerate(CLI::App& app) {
  auto* cmd = app.add_subcommand("generate", "Write a built-in scene");
  auto scene = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto cells = std::make_shared<double>(200000);
  cmd->add_option("scene", *scene, "Scene: wing (flow over a wing with an attached missile)")->required();
  cmd->add_option("--cells", *cells, "About this many tetrahedra (1e4 to 1e7 typical)")->capture_default_str();
  cmd->add_option("--out", *out, "Output .vtu")->required();
  cmd->callback([scene, out, cells] {
    if (*scene != "wing") throw InputError("unknown scene '" + *scene + "' (available: wing)");
    std::vector<PointTag> tags(1, PointTag{"body", {}});
    TetMesh m = generateWing(size_t(*cells), &tags[0].values);
    writeVtu(*out, m, true, tags);
    std::cerr << "tetvr: wrote " << *out << ": " << m.cells.size() << " tets, " << m.nodes.size() << " nodes, field '"
              << m.field << "' [" << m.scalarMin << ", " << m.scalarMax << "], point array 'body' (1 on the bodies' walls)\n";
  });
}

}  // namespace tetvr::cli
