// The Modbus TCP server (devices/modbus_server.h) fed arbitrary byte streams in arbitrary splits:
// framing, every function code, the register bank behind it, EOF in the middle of a frame. Each
// input gets a fresh server (a test-double detector, instant motion) on an ephemeral loopback
// port, so a crash reproduces from the input alone.
//
// Input: byte 0 seeds the split of the rest into chunks of 1-64 bytes, sent one after another on
// one connection, which is then half-closed: the server executes every complete frame, answers
// what it can and closes. Promises checked: the server closes the connection within 5 s (it never
// hangs on a client), and afterwards a new client is still answered.
#include "../common/loopback.h"
#include "../devices/test_doubles.h"
#include "fuzz_input.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <cerrno>
#include <chrono>
#include <cstdio>

using namespace gonio;

namespace {

int connect_to(int port) {
  const int fd = testing::connect_loopback(port);
  if (fd < 0) std::perror("connect");
  GONIO_FUZZ_CHECK(fd >= 0);
  return fd;
}

// Reads until the server closes `fd`; false if it has not within `limit`.
bool drained_until_closed(int fd, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  std::uint8_t sink[4096];
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 50) <= 0) continue;
    if (recv(fd, sink, sizeof sink, 0) <= 0) return true;
  }
  return false;
}

const bool kQuiet = [] {
  spdlog::set_level(spdlog::level::off);  // every request would be logged
  signal(SIGPIPE, SIG_IGN);
  return true;
}();

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  devices::ServerOptions options = devices::testing::loopback_options();
  options.partial_frame_timeout_s = 0.05;
  devices::testing::RunningServer server(devices::testing::test_config(0.0), options);
  const int port = server.server.port();

  const int fd = connect_to(port);
  std::uint32_t split = data[0] * 2654435761u + 1;
  for (std::size_t offset = 1; offset < size;) {
    split = split * 1664525u + 1013904223u;
    const std::size_t chunk = std::min<std::size_t>(size - offset, 1 + (split >> 26));
    if (send(fd, data + offset, chunk, MSG_NOSIGNAL) < 0) break;  // the server closed it: malformed
    offset += chunk;
  }
  shutdown(fd, SHUT_WR);
  GONIO_FUZZ_CHECK(drained_until_closed(fd, std::chrono::seconds(5)));
  close(fd);

  // The server carries on: a fresh client reads the status block.
  const int probe = connect_to(port);
  const std::uint8_t read_status[] = {0x00, 0x01, 0x00, 0x00, 0x00, 0x06, 0x01, 0x04, 0x00, 0x00, 0x00, 0x01};
  GONIO_FUZZ_CHECK(send(probe, read_status, sizeof read_status, MSG_NOSIGNAL) == sizeof read_status);
  std::uint8_t reply[64];
  pollfd p{probe, POLLIN, 0};
  int ready;
  do ready = poll(&p, 1, 5000);  // libFuzzer's timeout timer interrupts it with SIGALRM
  while (ready < 0 && errno == EINTR);
  GONIO_FUZZ_CHECK(ready == 1 && recv(probe, reply, sizeof reply, 0) == 11);
  close(probe);
  return 0;
}
