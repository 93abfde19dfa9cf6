// Result files are replaced whole or not at all; a child's output is quoted by its last lines.
#include "io/files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace gonio::io {
namespace {

std::string read_all(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

class FilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() / ("gonio-io-" + std::to_string(::getpid()));
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }
  std::filesystem::path directory_;
};

TEST_F(FilesTest, AtomicWriteReplacesWholeFiles) {
  const auto file = directory_ / "x.txt";
  write_file_atomically(file, "first");
  write_file_atomically(file, "second version");
  EXPECT_EQ(read_all(file), "second version");
  EXPECT_FALSE(std::filesystem::exists(directory_ / "x.txt.tmp"));
}

TEST_F(FilesTest, WritesIntoAMissingDirectoryFailNamingTheFile) {
  const auto file = directory_ / "no-such-dir" / "x.txt";
  try {
    write_file_atomically(file, "x");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-dir"), std::string::npos) << e.what();
  }
  EXPECT_THROW(write_text(file, "x"), std::runtime_error);
}

TEST(LastLinesTest, KeepsTheLastLinesWithoutTheTrailingNewline) {
  EXPECT_EQ(last_lines("a\nb\nc\nd\n", 2), "c\nd");
  EXPECT_EQ(last_lines("a\nb", 5), "a\nb");
  EXPECT_EQ(last_lines("", 3), "");
  EXPECT_EQ(last_lines("one line\n\n\n", 1), "one line");
}

}  // namespace
}  // namespace gonio::io
