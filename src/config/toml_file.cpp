#include "config/toml_file.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gonio::config {

toml::table parse_toml(std::string_view text, const std::string& file) {
  try {
    return toml::parse(text, file);
  } catch (const toml::parse_error& error) {
    throw std::runtime_error(fmt::format("{}:{}:{}: TOML syntax error: {}", file, error.source().begin.line,
                                         error.source().begin.column, error.description()));
  }
}

toml::table parse_toml_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot read: {}", file.string(), std::strerror(errno)));
  std::ostringstream text;
  text << in.rdbuf();
  return parse_toml(text.str(), file.string());
}

int line_of(const toml::node& node) { return static_cast<int>(node.source().begin.line); }
int line_of(const toml::key& key) { return static_cast<int>(key.source().begin.line); }

std::string located(const std::string& file, int line, const std::string& what) {
  return fmt::format("{}:{}: {}", file, line, what);
}

std::string located(const std::string& file, const toml::node& node, const std::string& what) {
  return located(file, line_of(node), what);
}

void fail_at(const std::string& file, int line, const std::string& what) {
  throw std::runtime_error(located(file, line, what));
}

void fail_at(const std::string& file, const toml::node& node, const std::string& what) {
  throw std::runtime_error(located(file, node, what));
}

}  // namespace gonio::config
