// Modbus RTU over a serial link: the server on one end of a socat pseudo-terminal pair, the
// client library on the other (8N1). A frame with a bad CRC is dropped and the link carries on.
#include "devices/modbus_client.h"
#include "test_doubles.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <regex>

using namespace gonio::devices;
using namespace gonio::devices::testing;
using namespace std::chrono_literals;

namespace {

// `socat -d -d pty,raw,echo=0 pty,raw,echo=0`, reading the two device names from its log.
struct PtyPair {
  PtyPair() {
    int err[2];
    if (pipe(err) != 0) return;
    pid = fork();
    if (pid == 0) {
      dup2(err[1], STDERR_FILENO);
      close(err[0]);
      execl("/usr/bin/socat", "socat", "-d", "-d", "pty,raw,echo=0", "pty,raw,echo=0", nullptr);
      _exit(127);
    }
    close(err[1]);
    std::string log;
    const std::regex pty(R"(PTY is (/dev/pts/\d+))");
    char buffer[512];
    while (ends.size() < 2) {
      const ssize_t n = read(err[0], buffer, sizeof buffer);
      if (n <= 0) break;
      log.append(buffer, static_cast<std::size_t>(n));
      ends.clear();
      for (auto it = std::sregex_iterator(log.begin(), log.end(), pty); it != std::sregex_iterator(); ++it)
        ends.push_back((*it)[1]);
    }
    log_fd = err[0];
  }
  ~PtyPair() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
    }
    if (log_fd >= 0) close(log_fd);
  }
  pid_t pid = -1;
  int log_fd = -1;
  std::vector<std::string> ends;
};

// A server on one end of a pseudo-terminal pair and a bare libmodbus RTU context (unit 1) on the
// other, for checking the wire behaviour without the client library.
class RawRtuLine : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists("/usr/bin/socat"))
      GTEST_SKIP() << "socat is not installed (it is in .ci/debian-packages.txt)";
    ASSERT_EQ(pty_.ends.size(), 2u) << "socat did not report two PTYs";
    ServerOptions options;
    options.rtu_device = pty_.ends[0];
    server_ = std::make_unique<RunningServer>(test_config(0.0), options);
    ctx = modbus_new_rtu(pty_.ends[1].c_str(), 115200, 'N', 8, 1);
    ASSERT_NE(ctx, nullptr);
    modbus_set_slave(ctx, 1);
    modbus_set_response_timeout(ctx, 0, 500'000);
    ASSERT_EQ(modbus_connect(ctx), 0) << modbus_strerror(errno);
  }
  void TearDown() override {
    if (!ctx) return;
    modbus_close(ctx);
    modbus_free(ctx);
  }
  modbus_t* ctx = nullptr;

 private:
  PtyPair pty_;
  std::unique_ptr<RunningServer> server_;
};

}  // namespace

TEST(ModbusRtu, CycleOverAPseudoTerminalPair) {
  if (!std::filesystem::exists("/usr/bin/socat"))
    GTEST_SKIP() << "socat is not installed (it is in .ci/debian-packages.txt)";
  PtyPair pty;
  ASSERT_EQ(pty.ends.size(), 2u) << "socat did not report two PTYs";
  ServerOptions options;
  options.rtu_device = pty.ends[0];
  options.rtu_baud = 115200;
  RunningServer s(test_config(0.0), options);
  InstrumentClient client(pty.ends[1], ClientOptions{.response_timeout = 500ms});
  EXPECT_EQ(client.report_server_id(), s.server.server_id());
  EXPECT_TRUE(client.read_status().ready());
  client.home(2s);
  auto st = client.move_to({20, 0, 50, 180, 0}, 2s);
  EXPECT_EQ(st.actual_deg[detector_theta], 50.0);
  st = client.measure(2s);
  EXPECT_EQ(st.measurement_count, 1u);
  EXPECT_GT(st.result.brdf, 0.25);
  try {
    client.read_registers(RegisterTable::holding, 1, 2);
    FAIL();
  } catch (const ModbusError& e) {
    EXPECT_EQ(e.exception_code(), 2) << e.what();
  }
  // A frame with a wrong CRC written straight onto the line: dropped, the next request works.
  {
    const int fd = open(pty.ends[1].c_str(), O_RDWR | O_NOCTTY);
    ASSERT_GE(fd, 0);
    const std::uint8_t bad[] = {0x01, 0x04, 0x00, 0x00, 0x00, 0x01, 0xDE, 0xAD};
    ASSERT_EQ(write(fd, bad, sizeof bad), static_cast<ssize_t>(sizeof bad));
    close(fd);
  }
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(client.read_f32(holding::detector_theta_target), 50.0f);
  EXPECT_GE(s.server.stats().malformed_frames.load(), 1u);
}

// Function codes libmodbus cannot frame by their code (08 diagnostics, 14 read file record,
// 2B encapsulated interface) still get exception 01 when their CRC holds, not silence; the
// request after them is served as usual.
TEST_F(RawRtuLine, WellFormedRequestsOfUnsupportedFunctionsGetIllegalFunction) {
  const std::vector<std::vector<std::uint8_t>> requests{
      {0x01, 0x08, 0x00, 0x00, 0x12, 0x34},                                      // diagnostics: return query data
      {0x01, 0x14, 0x07, 0x06, 0x00, 0x04, 0x00, 0x01, 0x00, 0x02},              // read file record
      {0x01, 0x2B, 0x0E, 0x01, 0x00},                                            // read device identification
  };
  for (const auto& request : requests) {
    ASSERT_GT(modbus_send_raw_request(ctx, request.data(), static_cast<int>(request.size())), 0);
    std::uint8_t reply[MODBUS_RTU_MAX_ADU_LENGTH];
    const int length = modbus_receive_confirmation(ctx, reply);
    ASSERT_EQ(length, 5) << "function " << std::hex << int(request[1]) << ": " << modbus_strerror(errno);
    EXPECT_EQ(reply[1], request[1] | 0x80);
    EXPECT_EQ(reply[2], 0x01);
  }
  std::uint16_t status = 0;
  EXPECT_EQ(modbus_read_input_registers(ctx, input::status.address, 1, &status), 1) << modbus_strerror(errno);
  EXPECT_TRUE(status & status_bit::ready);
}

// A master scanning the line asks units that do not exist. libmodbus' own receive would take the
// next frame after a request to another unit for that unit's answer and swallow it: the request
// to this server right after the unanswered one was lost.
TEST_F(RawRtuLine, ARequestToAnAbsentUnitDoesNotSwallowTheNextOne) {
  modbus_set_response_timeout(ctx, 0, 200'000);  // each absent unit costs the master this long
  for (int absent : {6, 2, 247}) {
    std::uint16_t status = 0;
    modbus_set_slave(ctx, absent);
    EXPECT_EQ(modbus_read_input_registers(ctx, input::status.address, 1, &status), -1) << "unit " << absent;
    modbus_set_slave(ctx, 1);
    EXPECT_EQ(modbus_read_input_registers(ctx, input::status.address, 1, &status), 1)
        << "the request after one to unit " << absent << ": " << modbus_strerror(errno);
  }
}

// Unit 0 is the RTU broadcast: executed by every server on the line, answered by none.
TEST_F(RawRtuLine, ABroadcastIsExecutedButNotAnswered) {
  const std::uint8_t broadcast[] = {0x00, 0x06, 0x00, static_cast<std::uint8_t>(holding::hemisphere_theta_bins.address),
                                    0x00, 0x09};
  modbus_set_response_timeout(ctx, 0, 200'000);
  ASSERT_GT(modbus_send_raw_request(ctx, broadcast, sizeof broadcast), 0);
  std::uint8_t reply[MODBUS_RTU_MAX_ADU_LENGTH];
  EXPECT_EQ(modbus_receive_confirmation(ctx, reply), -1) << "a broadcast was answered";
  std::uint16_t bins = 0;
  ASSERT_EQ(modbus_read_registers(ctx, holding::hemisphere_theta_bins.address, 1, &bins), 1) << modbus_strerror(errno);
  EXPECT_EQ(bins, 9);
}
