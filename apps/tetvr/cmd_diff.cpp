// tetvr diff A.npy B.npy: max and mean absolute error, PSNR; non-zero exit past
// the given thresholds; writes a difference image.
#include <iostream>

#include "commands.hpp"
#include "tetvr/image.hpp"
#include "tetvr/output_guard.hpp"
#include "tetvr/types.hpp"

namespace tetvr::cli {

void addDiff(CLI::App& app) {
  auto* cmd = app.add_subcommand("diff", "Compare two NPY images");
  struct Opts {
    std::string a, b, out;
    double maxError = -1, minPsnr = -1;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("a", o->a, "First image (.npy)")->required();
  cmd->add_option("b", o->b, "Second image (.npy)")->required();
  cmd->add_option("--max-error", o->maxError, "Fail if the max absolute error exceeds this");
  cmd->add_option("--min-psnr", o->minPsnr, "Fail if the PSNR (dB, peak 1) is below this");
  cmd->add_option("--out", o->out, "Write a difference image (PNG)");
  cmd->callback([o] {
    OutputGuard({o->a, o->b}).check("--out", o->out);
    Image a = readNpy(o->a), b = readNpy(o->b);
    ImageDiff d = diffImages(a, b);
    std::cout << "max_abs_error " << d.maxAbs << "\nmean_abs_error " << d.meanAbs << "\npsnr_db " << d.psnr << "\n";
    if (!o->out.empty()) writeDiffPng(o->out, a, b, o->maxError > 0 ? o->maxError : (d.maxAbs > 0 ? d.maxAbs : 1));
    bool bad = (o->maxError >= 0 && d.maxAbs > o->maxError) || (o->minPsnr >= 0 && d.psnr < o->minPsnr);
    if (bad) throw InputError("images differ beyond the thresholds");
  });
}

}  // namespace tetvr::cli
