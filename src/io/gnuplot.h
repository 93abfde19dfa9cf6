#pragma once
// PNG plots through gnuplot run as a child process: every plot is a .dat file and a .gp script
// written beside the PNG, so a user without gnuplot (or wanting another look) still has both.
#include <filesystem>
#include <string>

namespace gonio::io {

// The terminal lines every script starts with: pngcairo where gnuplot has it, png otherwise.
extern const char* const kGnuplotPngTerminal;

// A gnuplot string literal ("..." with " and \ escaped).
std::string gnuplot_quote(const std::string& text);

// Runs `gnuplot SCRIPT` in `directory` (the script's relative paths resolve there), its output
// appended to gnuplot.log. Empty on success, else a warning saying what to run by hand.
std::string run_gnuplot(const std::filesystem::path& directory, const std::string& script);

}  // namespace gonio::io
