#pragma once
// Report sections written by another gonio command run as a child process of this binary: its
// Markdown embedded (headings one level down, links re-rooted), or why it is not there.
#include <filesystem>
#include <string>
#include <vector>

namespace gonio::report {

// What to run and where its output goes: `gonio COMMAND ARGUMENTS` writes DIRECTORY/MARKDOWN_NAME,
// which the report links from FOLDER (DIRECTORY relative to the report).
struct ChildCommand {
  std::string command;
  std::vector<std::string> arguments;
  std::filesystem::path directory;
  std::string markdown_name;
  std::string folder;
};

// Runs the child (if `available`) and returns the section text: how it was produced, its
// Markdown, and on failure its exit status with the last lines of its output.
std::string child_section(const ChildCommand& child, bool available);

// A child's Markdown embedded under the report's headings: headings one level down, relative
// links prefixed by `folder`.
std::string embedded_markdown(const std::string& markdown, const std::string& folder);

// Single-quoted for /bin/sh.
std::string shell_quote(const std::string& text);

}  // namespace gonio::report
