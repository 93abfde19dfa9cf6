#pragma once
// Reading TOML files (campaign files, the instrument profile) so that every error says where:
//   FILE:LINE:COL: TOML syntax error: WHAT   a file that does not parse
//   FILE:LINE: WHAT                          a value that parses but is wrong (LINE: its node's)
// The formats that check the values (src/campaign/campaign.cpp, devices/instrument_config.cpp)
// build their messages on these.
#include <toml++/toml.h>

#include <filesystem>
#include <string>
#include <string_view>

namespace gonio::config {

// Parses `text`, named `file` in messages. Throws std::runtime_error
// "FILE:LINE:COL: TOML syntax error: DESCRIPTION".
toml::table parse_toml(std::string_view text, const std::string& file);

// Reads and parses `file`; a file that cannot be read is "FILE: cannot read: REASON".
toml::table parse_toml_file(const std::filesystem::path& file);

// The first line of a node, or of a key, in its file (1-based).
int line_of(const toml::node& node);
int line_of(const toml::key& key);

// "FILE:LINE: what".
std::string located(const std::string& file, int line, const std::string& what);
std::string located(const std::string& file, const toml::node& node, const std::string& what);

// Throw std::runtime_error with the located message.
[[noreturn]] void fail_at(const std::string& file, int line, const std::string& what);
[[noreturn]] void fail_at(const std::string& file, const toml::node& node, const std::string& what);

}  // namespace gonio::config
