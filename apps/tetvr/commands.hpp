// The tetvr subcommands: one file each.
#pragma once
#include <CLI/CLI.hpp>

namespace tetvr::cli {

void addRender(CLI::App& app);
void addInfo(CLI::App& app);
void addGenerate(CLI::App& app);
void addDiff(CLI::App& app);
void addSimulate(CLI::App& app);
void addPlot(CLI::App& app);
void addSplit(CLI::App& app);
void addView(CLI::App& app);
// `tetvr view ...`: replaces the process with the Python viewer (returns only on failure).
int execViewer(int argc, char** argv);

// Parses "WxH".
void parseSize(const std::string& s, int& w, int& h);
// "a,b,c" -> {a, b, c} (empty items dropped).
std::vector<std::string> splitList(const std::string& s);

}  // namespace tetvr::cli
