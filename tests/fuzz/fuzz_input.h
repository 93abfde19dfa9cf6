#pragma once
// What every fuzz target of tests/fuzz/ shares: the libFuzzer entry point, a scratch file for the
// readers that only take a path, and the check that turns a broken promise into a crash.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

// Each fuzz_*.cpp defines it. libFuzzer calls it with every input it tries; in the default build
// tests/fuzz/replay_main.cpp calls it with every file of the target's seed corpus.
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace gonio::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Writes the input to `name` in this process's scratch directory and returns its path. The
// directory is made under $TMPDIR on first use and removed at exit; a name is overwritten by every
// input, so a run leaves nothing behind and uses a bounded amount of disk.
std::filesystem::path scratch_file(std::string_view name, std::string_view bytes);

// Called when a property a header promises does not hold for a value the reader accepted: prints
// it and aborts, which libFuzzer reports as a crash (saving the input) and ctest as a failure.
[[noreturn]] void broken_promise(const char* condition, const char* file, int line);

}  // namespace gonio::fuzz

#define GONIO_FUZZ_CHECK(condition) \
  ((condition) ? static_cast<void>(0) : ::gonio::fuzz::broken_promise(#condition, __FILE__, __LINE__))
