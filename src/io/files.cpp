#include "io/files.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <stdexcept>
#include <unistd.h>

namespace gonio::io {

void write_file_atomically(const std::filesystem::path& file, std::string_view content) {
  const std::filesystem::path temporary = file.string() + ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(fmt::format("{}: cannot create: {}", temporary.string(), std::strerror(errno)));
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      ::unlink(temporary.c_str());  // no half-written temporary left behind
      throw std::runtime_error(fmt::format("{}: write failed: {}", temporary.string(), std::strerror(error)));
    }
    written += std::size_t(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const int sync_error = errno;
  const bool closed = ::close(fd) == 0;  // closed whatever fsync said
  if (!synced || !closed) {
    const int error = synced ? errno : sync_error;
    ::unlink(temporary.c_str());
    throw std::runtime_error(fmt::format("{}: {} failed: {}", temporary.string(), synced ? "close" : "fsync",
                                         std::strerror(error)));
  }
  std::filesystem::rename(temporary, file);
  const std::filesystem::path directory = file.parent_path().empty() ? "." : file.parent_path();
  const int dir_fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

void write_text(const std::filesystem::path& file, std::string_view text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(fmt::format("cannot write {}", file.string()));
}

std::string last_lines(const std::string& text, int count) {
  std::size_t end = text.size();
  while (end > 0 && text[end - 1] == '\n') --end;
  std::size_t begin = end;
  for (int seen = 0; begin > 0; --begin)
    if (text[begin - 1] == '\n' && ++seen == count) break;
  return text.substr(begin, end - begin);
}

}  // namespace gonio::io
