// tetvr: parallel cell-projection volume renderer for tetrahedral meshes.
#include <iostream>

#include "commands.hpp"
#include "tetvr/types.hpp"

int main(int argc, char** argv) {
  CLI::App app{"tetvr: exact cell-projection volume rendering of unstructured tetrahedral meshes"};
  app.require_subcommand(1);
  tetvr::cli::addRender(app);
  tetvr::cli::addInfo(app);
  tetvr::cli::addGenerate(app);
  tetvr::cli::addDiff(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const tetvr::InputError& e) {
    std::cerr << "tetvr: error: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "tetvr: error: out of memory\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "tetvr: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
