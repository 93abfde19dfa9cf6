#include "io/gnuplot.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

extern char** environ;

namespace gonio::io {

const char* const kGnuplotPngTerminal =
    "if (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) {\n"
    "  set terminal pngcairo size 960,640 enhanced font \"Sans,11\"\n"
    "} else {\n"
    "  set terminal png size 960,640\n"
    "}\n";

std::string gnuplot_quote(const std::string& text) {
  std::string quoted = "\"";
  for (char c : text) quoted += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return quoted + "\"";
}

std::string run_gnuplot(const std::filesystem::path& directory, const std::string& script) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, directory.c_str());
  posix_spawn_file_actions_addopen(&actions, 1, "gnuplot.log", O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::string program = "gnuplot", argument = script;
  char* argv[] = {program.data(), argument.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    return fmt::format("gnuplot could not be started ({}); the data and {} are in {}, run gnuplot there to plot",
                       std::strerror(rc), script, directory.string());
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return fmt::format("gnuplot failed on {} (see {})", (directory / script).string(),
                       (directory / "gnuplot.log").string());
  return {};
}

}  // namespace gonio::io
