#pragma once
// Writing result files so that a crash never leaves a half-written one behind.
#include <filesystem>
#include <string>
#include <string_view>

namespace gonio::io {

// Writes `content` to `file` atomically: a temporary file beside it, fsync, rename, fsync of the
// directory. Readers see the old file or the new one, never a mix. Throws std::runtime_error
// naming the file on failure.
void write_file_atomically(const std::filesystem::path& file, std::string_view content);

// The last `count` lines of `text` (all of it if it has fewer), without a trailing newline: the
// part of a child process's output a warning quotes.
std::string last_lines(const std::string& text, int count);

// Plain write (data and scripts that are regenerated on every run); throws naming the file.
void write_text(const std::filesystem::path& file, std::string_view text);

}  // namespace gonio::io
