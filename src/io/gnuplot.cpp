#include "io/gnuplot.h"

#include "io/files.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

namespace gonio::io {
namespace {

void append_to_log(const std::filesystem::path& log, const std::string& text) {
  static std::mutex log_mutex;  // jobs rendered at once in one directory share its log
  std::lock_guard<std::mutex> lock(log_mutex);
  std::ofstream(log, std::ios::app | std::ios::binary) << text;
}

struct ChildRun {
  int spawn_error = 0;  // errno of a failed start, 0 if gnuplot ran
  int wait_status = 0;
  std::string output;  // stdout and stderr together
};

// Runs `program script` in `directory`, its stdout and stderr read through one pipe.
ChildRun run_child(const std::string& program, const std::filesystem::path& directory, const std::string& script) {
  ChildRun run;
  int pipe_ends[2];
  if (::pipe(pipe_ends) != 0) {
    run.spawn_error = errno;
    return run;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, directory.c_str());
  posix_spawn_file_actions_adddup2(&actions, pipe_ends[1], 1);
  posix_spawn_file_actions_adddup2(&actions, pipe_ends[1], 2);
  posix_spawn_file_actions_addclose(&actions, pipe_ends[0]);
  posix_spawn_file_actions_addclose(&actions, pipe_ends[1]);
  std::string program_name = program, argument = script;
  char* argv[] = {program_name.data(), argument.data(), nullptr};
  pid_t pid = 0;
  run.spawn_error = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_ends[1]);
  if (run.spawn_error == 0) {
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::read(pipe_ends[0], buffer, sizeof buffer);
      if (n > 0) run.output.append(buffer, std::size_t(n));
      else if (n == 0 || errno != EINTR) break;
    }
    while (::waitpid(pid, &run.wait_status, 0) < 0 && errno == EINTR) {
    }
  }
  ::close(pipe_ends[0]);
  return run;
}

}  // namespace

std::string gnuplot_quote(const std::string& text) {
  std::string quoted = "\"";
  for (char c : text) quoted += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return quoted + "\"";
}

std::string png_terminal(int width_px, int height_px, int font_pt) {
  return fmt::format("if (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) {{\n"
                     "  set terminal pngcairo size {0},{1} enhanced font \"Sans,{2}\"\n"
                     "}} else {{\n"
                     "  set terminal png size {0},{1}\n"
                     "}}\n",
                     width_px, height_px, font_pt);
}

std::string PlotStatus::message() const {
  const std::string directory = script.parent_path().string(), name = script.filename().string();
  switch (outcome) {
    case PlotOutcome::rendered:
      return {};
    case PlotOutcome::gnuplot_missing:
      return fmt::format("gnuplot could not be started ({}); the data and {} are in {}, run gnuplot there to plot",
                         output_tail, name, directory);
    case PlotOutcome::gnuplot_failed:
      return fmt::format("gnuplot failed on {} (exit code {}): {} (see {})", script.string(), exit_code,
                         output_tail.empty() ? "no output" : output_tail,
                         (script.parent_path() / "gnuplot.log").string());
  }
  return {};
}

namespace {

// Writes the job's data files and its script; throws naming the file that could not be written.
void write_plot_files(const PlotJob& job) {
  for (const PlotDataFile& file : job.data) write_text(job.directory / file.name, file.text);
  write_text(job.script_path(),
             job.terminal + fmt::format("set output {}\n", gnuplot_quote(job.stem + ".png")) + job.commands);
}

}  // namespace

PlotStatus render(const PlotJob& job, const std::string& gnuplot) {
  write_plot_files(job);
  PlotStatus status;
  status.png = job.png_path();
  status.script = job.script_path();
  std::filesystem::remove(status.png);  // a PNG from an earlier run must not pass for this one
  const ChildRun run = run_child(gnuplot, job.directory, status.script.filename().string());
  if (run.spawn_error != 0) {
    status.outcome = PlotOutcome::gnuplot_missing;
    status.output_tail = std::strerror(run.spawn_error);
    return status;
  }
  append_to_log(job.directory / "gnuplot.log", run.output);
  const bool exited_zero = WIFEXITED(run.wait_status) && WEXITSTATUS(run.wait_status) == 0;
  if (exited_zero && std::filesystem::exists(status.png) && std::filesystem::file_size(status.png) > 0) return status;
  std::filesystem::remove(status.png);  // gnuplot opens the PNG at `set output`: an empty or partial one
  status.outcome = PlotOutcome::gnuplot_failed;
  status.exit_code = WIFEXITED(run.wait_status) && !exited_zero ? WEXITSTATUS(run.wait_status) : -1;
  status.output_tail = last_lines(run.output, 3);
  if (exited_zero)
    status.output_tail = "it wrote no PNG" + (status.output_tail.empty() ? "" : "; " + status.output_tail);
  return status;
}

std::vector<PlotStatus> render_all(const std::vector<PlotJob>& jobs, const std::string& gnuplot) {
  std::vector<PlotStatus> statuses(jobs.size());
  if (jobs.empty()) return statuses;
  // The first job alone tells whether gnuplot starts at all.
  statuses[0] = render(jobs[0], gnuplot);
  if (statuses[0].outcome == PlotOutcome::gnuplot_missing) {
    for (std::size_t k = 1; k < jobs.size(); ++k) {
      write_plot_files(jobs[k]);  // the files still let the user plot by hand
      statuses[k] = statuses[0];
      statuses[k].png = jobs[k].png_path();
      statuses[k].script = jobs[k].script_path();
    }
    return statuses;
  }
  // The rest at once, a gnuplot per core: jobs touch only their own files, and each status goes
  // to its job's slot, so the report is in job order whatever finished first.
  std::atomic<std::size_t> next{1};
  const auto work = [&] {
    for (std::size_t k = next++; k < jobs.size(); k = next++) statuses[k] = render(jobs[k], gnuplot);
  };
  const std::size_t workers = std::min<std::size_t>(std::max(1u, std::thread::hardware_concurrency()), jobs.size() - 1);
  std::vector<std::thread> threads;
  for (std::size_t w = 1; w < workers; ++w) threads.emplace_back(work);
  work();
  for (std::thread& thread : threads) thread.join();
  return statuses;
}

std::vector<std::filesystem::path> rendered_pngs(const std::vector<PlotStatus>& statuses) {
  std::vector<std::filesystem::path> pngs;
  for (const PlotStatus& status : statuses)
    if (status.rendered()) pngs.push_back(status.png);
  return pngs;
}

std::vector<std::string> plot_warnings(const std::vector<PlotStatus>& statuses) {
  std::vector<std::string> warnings;
  bool missing_reported = false;
  for (const PlotStatus& status : statuses) {
    if (status.rendered()) continue;
    if (status.outcome == PlotOutcome::gnuplot_missing) {
      if (missing_reported) continue;
      missing_reported = true;
    }
    warnings.push_back(status.message());
  }
  return warnings;
}

}  // namespace gonio::io
