// The Modbus RTU server (devices/modbus_server.h) on a pseudo-terminal, fed arbitrary byte streams
// in arbitrary splits: libmodbus' RTU framing, the CRC check, unsupported function codes read up
// to the line's silence, broadcasts. Each input gets a fresh server on a fresh pseudo-terminal.
//
// Input: byte 0 seeds the split of the rest into chunks of 1-64 bytes written to the line. Then
// the line stays silent longer than any frame may pause (so whatever was partial is dropped) and
// a valid status read must be answered: the line never stays wedged by what came before.
// Slow by nature (each input waits out the silence, ~0.2 s): a robustness check of the serial
// path beside fuzz_modbus_tcp, which covers the request handling itself at full speed.
#include "../devices/test_doubles.h"
#include "fuzz_input.h"

#include <fcntl.h>
#include <cerrno>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <thread>
#include <vector>

using namespace gonio;
using namespace std::chrono_literals;

namespace {

const bool kQuiet = [] {
  spdlog::set_level(spdlog::level::off);
  return true;
}();

// Reads what the server wrote until `quiet` passes with nothing new (waiting up to `first` for
// the first byte).
std::vector<std::uint8_t> read_until_quiet(int fd, std::chrono::milliseconds quiet,
                                           std::chrono::milliseconds first = 0ms) {
  std::vector<std::uint8_t> bytes;
  std::uint8_t chunk[512];
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const auto wait = bytes.empty() ? std::max(first, quiet) : quiet;
    const int ready = poll(&p, 1, static_cast<int>(wait.count()));
    if (ready < 0 && errno == EINTR) continue;  // libFuzzer's timeout timer (SIGALRM)
    if (ready <= 0) return bytes;
    const ssize_t n = read(fd, chunk, sizeof chunk);
    if (n <= 0) return bytes;
    bytes.insert(bytes.end(), chunk, chunk + n);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  int line = -1, device = -1;
  char device_name[64];
  GONIO_FUZZ_CHECK(openpty(&line, &device, device_name, nullptr, nullptr) == 0);
  termios raw{};
  tcgetattr(line, &raw);
  cfmakeraw(&raw);
  tcsetattr(line, TCSANOW, &raw);
  devices::ServerOptions options;
  options.rtu_device = device_name;
  {
    devices::testing::RunningServer server(devices::testing::test_config(0.0), options);
    std::uint32_t split = data[0] * 2654435761u + 1;
    for (std::size_t offset = 1; offset < size;) {
      split = split * 1664525u + 1013904223u;
      const std::size_t chunk = std::min<std::size_t>(size - offset, 1 + (split >> 26));
      GONIO_FUZZ_CHECK(write(line, data + offset, chunk) == static_cast<ssize_t>(chunk));
      offset += chunk;
    }
    read_until_quiet(line, 150ms);  // well over the server's 50 ms byte timeout and 20 ms silence

    const std::uint8_t read_status[] = {0x01, 0x04, 0x00, 0x00, 0x00, 0x01, 0x31, 0xCA};
    GONIO_FUZZ_CHECK(write(line, read_status, sizeof read_status) == sizeof read_status);
    const std::vector<std::uint8_t> reply = read_until_quiet(line, 50ms, 2000ms);
    // Ends with unit 1, FC04, 2 bytes, the status word, CRC (a late answer to one of the input's
    // own frames may come before it on a loaded machine).
    const std::size_t n = reply.size();
    GONIO_FUZZ_CHECK(n >= 7 && reply[n - 7] == 0x01 && reply[n - 6] == 0x04 && reply[n - 5] == 0x02);
  }
  close(line);
  close(device);
  return 0;
}
