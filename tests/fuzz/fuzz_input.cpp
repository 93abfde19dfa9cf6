#include "fuzz_input.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace gonio::fuzz {
namespace {

// The scratch directory, removed (with what the readers were given) when the process exits.
class ScratchDirectory {
 public:
  ScratchDirectory() {
    std::string pattern = (std::filesystem::temp_directory_path() / "gonio-fuzz-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw std::system_error(errno, std::generic_category(), "mkdtemp " + pattern);
    path_ = pattern;
  }
  ~ScratchDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace

std::filesystem::path scratch_file(std::string_view name, std::string_view bytes) {
  static const ScratchDirectory directory;
  const std::filesystem::path file = directory.path() / name;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {  // the harness failing is not a finding: stop loudly rather than fuzz nothing
    std::fprintf(stderr, "fuzz: cannot write the scratch file %s\n", file.c_str());
    std::abort();
  }
  return file;
}

void broken_promise(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: GONIO_FUZZ_CHECK(%s) failed\n", file, line, condition);
  std::abort();
}

}  // namespace gonio::fuzz
