#include "report/child_section.h"

#include "io/files.h"

#include <fmt/format.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

namespace gonio::report {
namespace {

namespace fs = std::filesystem;

// `/proc/self/exe ARGUMENTS`, stdout and stderr into `log`; its exit status, -1 if it could not
// run or died from a signal.
int run_self(const std::vector<std::string>& arguments, const fs::path& log) {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  std::string command = error ? std::string("gonio") : self.string();
  for (const auto& argument : arguments) command += " " + shell_quote(argument);
  const int status = std::system((command + " > " + shell_quote(log.string()) + " 2>&1").c_str());
  return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string embedded_markdown(const std::string& markdown, const std::string& folder) {
  const std::regex relative_link(R"(\]\((?!https?:|/|#)([^)]+)\))");
  std::string text = std::regex_replace(markdown, relative_link, "](" + folder + "/$1)");
  text = std::regex_replace(text, std::regex(R"((^|\n)#)"), "$1###");
  return text;
}

std::string child_section(const ChildCommand& child, bool available) {
  if (!available)
    return fmt::format("**Unavailable:** this gonio has no `{}` command (not built into this binary), so this "
                       "section could not be produced.\n\n",
                       child.command);
  fs::create_directories(child.directory);
  const fs::path log = child.directory / (child.command + ".log");
  std::vector<std::string> full = {child.command};
  full.insert(full.end(), child.arguments.begin(), child.arguments.end());
  const int exit_status = run_self(full, log);
  std::string shown = "gonio";
  for (const auto& argument : full) shown += " " + shell_quote(argument);
  const std::string log_link = child.folder + "/" + log.filename().string();
  std::string text =
      fmt::format("Produced by `{}` (exit status {}; output in [{}]({})).\n\n", shown, exit_status, log_link, log_link);
  const fs::path markdown = child.directory / child.markdown_name;
  if (exit_status != 0)
    text += fmt::format("**{}:** `gonio {}` exited with status {}{}. Last lines of its output:\n\n```\n{}\n```\n\n",
                        exit_status == 1 && fs::exists(markdown) ? "Agreement check failed" : "Unavailable",
                        child.command, exit_status,
                        exit_status == -1 ? " (could not run, or died from a signal)" : "",
                        io::last_lines(read_text(log), 15));
  if (fs::exists(markdown)) {
    text += embedded_markdown(read_text(markdown), child.folder) + "\n";
  } else if (exit_status == 0) {
    text += fmt::format("**Unavailable:** `gonio {}` succeeded but wrote no {}.\n\n", child.command,
                        child.markdown_name);
  }
  return text;
}

}  // namespace gonio::report
