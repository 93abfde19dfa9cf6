#pragma once
// PNG plots through gnuplot run as a child process. Every plot is its data files and a .gp script
// written beside the PNG, so a user without gnuplot (or wanting another look) still has both.
//
// A plot is described by a PlotJob and drawn by render(job); render_all(jobs) draws a list of
// them. A job touches only its own files, so jobs are independent of each other.
#include <filesystem>
#include <string>
#include <vector>

namespace gonio::io {

// A gnuplot string literal ("..." with " and \ escaped).
std::string gnuplot_quote(const std::string& text);

// The terminal lines a script starts with: pngcairo where gnuplot has it, png otherwise.
std::string png_terminal(int width_px = 960, int height_px = 640, int font_pt = 11);

struct PlotDataFile {
  std::string name;  // relative to the job's directory, as the script names it
  std::string text;
};

// One PNG: DIRECTORY/STEM.png from DIRECTORY/STEM.gp, which is `terminal`, `set output "STEM.png"`
// and `commands`. The script runs in `directory`, so its relative data file names resolve there.
struct PlotJob {
  std::filesystem::path directory;
  std::string stem;
  std::vector<PlotDataFile> data;
  std::string commands;
  std::string terminal = png_terminal();

  std::filesystem::path script_path() const { return directory / (stem + ".gp"); }
  std::filesystem::path png_path() const { return directory / (stem + ".png"); }
};

enum class PlotOutcome { rendered, gnuplot_missing, gnuplot_failed };

struct PlotStatus {
  PlotOutcome outcome = PlotOutcome::rendered;
  std::filesystem::path png;     // the job's PNG (exists only when rendered)
  std::filesystem::path script;  // the job's script
  int exit_code = 0;             // gnuplot's exit code when it failed (-1: killed by a signal or no PNG)
  std::string output_tail;       // gnuplot_missing: why it could not start; gnuplot_failed: its last lines

  bool rendered() const { return outcome == PlotOutcome::rendered; }
  // The warning a user reads: what failed, and what to run by hand. Empty when rendered.
  std::string message() const;
};

// The program run for gnuplot: a name looked up in PATH or a path.
inline constexpr const char* kGnuplotProgram = "gnuplot";

// Writes the job's data files and its script (throwing naming a file that could not be written),
// removes an old PNG, runs gnuplot and reports what happened. gnuplot's output is appended to
// DIRECTORY/gnuplot.log.
PlotStatus render(const PlotJob& job, const std::string& gnuplot = kGnuplotProgram);

// Renders the jobs, the first alone, the rest in parallel (one gnuplot per core); the statuses are
// in job order. When the first finds gnuplot missing the others have their files written but are
// not run (each is reported missing).
std::vector<PlotStatus> render_all(const std::vector<PlotJob>& jobs, const std::string& gnuplot = kGnuplotProgram);

// The PNGs rendered, in job order.
std::vector<std::filesystem::path> rendered_pngs(const std::vector<PlotStatus>& statuses);

// One warning per failed job; a missing gnuplot is one warning for all jobs.
std::vector<std::string> plot_warnings(const std::vector<PlotStatus>& statuses);

}  // namespace gonio::io
