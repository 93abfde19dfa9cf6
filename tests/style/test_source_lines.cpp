// The code stays within the 120 columns .clang-format describes: every line of every C++ source, CMake file and
// config under the source tree, counted in characters (UTF-8 code points), not bytes. Fuzz corpora are inputs,
// not code, and are left out.
#include <gtest/gtest.h>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kColumnLimit = 120;

std::size_t code_points(const std::string& line) {
  std::size_t count = 0;
  for (unsigned char byte : line) count += (byte & 0xC0) != 0x80;  // continuation bytes are not characters
  return count;
}

bool is_checked(const fs::path& path) {
  if (path.string().find("/corpus/") != std::string::npos) return false;
  const std::string name = path.filename().string(), extension = path.extension().string();
  return extension == ".cpp" || extension == ".h" || extension == ".toml" || extension == ".py" ||
         name == "CMakeLists.txt";
}

}  // namespace

TEST(SourceLines, StayWithinTheColumnLimit) {
  std::vector<std::string> too_long;
  std::size_t files = 0;
  for (const char* folder : {"src", "devices", "geometry", "tests", "configs"}) {
    for (const auto& entry : fs::recursive_directory_iterator(fs::path(GONIO_SOURCE_DIR) / folder)) {
      if (!entry.is_regular_file() || !is_checked(entry.path())) continue;
      ++files;
      std::ifstream in(entry.path());
      std::string line;
      for (int number = 1; std::getline(in, line); ++number)
        if (code_points(line) > kColumnLimit)
          too_long.push_back(fs::relative(entry.path(), GONIO_SOURCE_DIR).string() + ":" + std::to_string(number) +
                             ": " + std::to_string(code_points(line)) + " columns");
    }
  }
  EXPECT_GT(files, 100u) << "the source tree was not found at " << GONIO_SOURCE_DIR;
  std::string listing;
  for (const auto& place : too_long) listing += "\n  " + place;
  EXPECT_TRUE(too_long.empty()) << too_long.size() << " lines over " << kColumnLimit << " columns:" << listing;
}
