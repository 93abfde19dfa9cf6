#pragma once
// A TCP connection to 127.0.0.1:port, for tests, fuzz targets and load tests that speak to the
// Modbus server byte by byte. Returns the socket, or -1 (errno set) if the connection failed.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>

namespace gonio::testing {

inline int connect_loopback(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  // A signal (libFuzzer's SIGALRM, say) may interrupt connect(); the attempt goes on: wait for it.
  while (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 && errno != EISCONN) {
    if (errno != EINTR && errno != EALREADY && errno != EINPROGRESS) {
      const int error = errno;
      close(fd);
      errno = error;
      return -1;
    }
    usleep(100);
  }
  return fd;
}

}  // namespace gonio::testing
