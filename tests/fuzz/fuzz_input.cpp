#include "fuzz_input.h"

#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include <unistd.h>

namespace gonio::fuzz {
namespace {

constexpr std::string_view kPrefix = "gonio-fuzz-";  // then the owner's pid, '-' and mkdtemp's suffix

// A crash or a timeout ends the process without destructors (libFuzzer saves the input and exits),
// leaving its scratch directory behind: each process removes those whose owner is gone.
void remove_orphans(const std::filesystem::path& parent) {
  std::error_code ignored;
  for (const auto& entry : std::filesystem::directory_iterator(parent, ignored)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kPrefix, 0) != 0) continue;
    const char* digits = name.c_str() + kPrefix.size();
    pid_t owner = 0;
    const auto [end, error] = std::from_chars(digits, name.c_str() + name.size(), owner);
    if (error != std::errc() || *end != '-') continue;
    if (kill(owner, 0) == -1 && errno == ESRCH) std::filesystem::remove_all(entry.path(), ignored);
  }
}

// The scratch directory, removed (with what the readers were given) when the process exits.
class ScratchDirectory {
 public:
  ScratchDirectory() {
    const std::filesystem::path parent = std::filesystem::temp_directory_path();
    remove_orphans(parent);
    std::string pattern = (parent / (std::string(kPrefix) + std::to_string(getpid()) + "-XXXXXX")).string();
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
