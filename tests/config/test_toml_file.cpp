// The one TOML reader: a syntax error names file, line and column; a value's error names file and
// its node's line; a file that cannot be read says so.
#include "config/toml_file.h"

#include "common/scratch_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

namespace gonio::config {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "no error";
}

TEST(TomlFile, ASyntaxErrorNamesFileLineAndColumn) {
  // Line 3, column 8: the value is missing after '='.
  const std::string e = error_of([] { (void)parse_toml("a = 1\n[t]\nname = \n", "x.toml"); });
  EXPECT_THAT(e, StartsWith("x.toml:3:8: TOML syntax error: "));
}

TEST(TomlFile, AValueErrorNamesItsNodesLine) {
  const toml::table root = parse_toml("a = 1\n\n[t]\nname = \"n\"\n", "x.toml");
  const toml::node& name = *root["t"]["name"].node();
  EXPECT_EQ(line_of(name), 4);
  EXPECT_EQ(located("x.toml", name, "t.name: too short"), "x.toml:4: t.name: too short");
  EXPECT_EQ(error_of([&] { fail_at("x.toml", name, "bad"); }), "x.toml:4: bad");
  EXPECT_EQ(error_of([] { fail_at("x.toml", 7, "bad"); }), "x.toml:7: bad");
  for (auto&& [key, node] : *root["t"].as_table()) EXPECT_EQ(line_of(key), 4);
}

TEST(TomlFile, AFileIsReadAndParsedOrNamedAsUnreadable) {
  const std::filesystem::path dir = gonio::testing::fresh_directory("toml-file");
  std::ofstream(dir / "good.toml") << "[t]\nv = 2.5\n";
  EXPECT_EQ(parse_toml_file(dir / "good.toml")["t"]["v"].value<double>(), 2.5);
  std::ofstream(dir / "bad.toml") << "[t\n";
  EXPECT_THAT(error_of([&] { (void)parse_toml_file(dir / "bad.toml"); }),
              StartsWith((dir / "bad.toml").string() + ":1:"));
  EXPECT_THAT(error_of([&] { (void)parse_toml_file(dir / "missing.toml"); }),
              StartsWith((dir / "missing.toml").string() + ": cannot read: "));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gonio::config
