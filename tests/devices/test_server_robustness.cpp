// A slow, silent or malformed client does not stall the others; the connection limit holds;
// silent connections are survived (and expire after the idle timeout).
#include "common/loopback.h"
#include "devices/modbus_client.h"
#include "test_doubles.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <thread>

using namespace gonio::devices;
using namespace gonio::devices::testing;
using namespace std::chrono_literals;

namespace {

int raw_connect(int port) {
  const int fd = gonio::testing::connect_loopback(port);
  EXPECT_GE(fd, 0) << std::strerror(errno);
  return fd;
}

// True when the server closed `fd` (recv sees EOF or a reset) within `wait`.
bool closed_by_server(int fd, std::chrono::milliseconds wait) {
  timeval tv{0, static_cast<suseconds_t>(std::chrono::microseconds(wait).count())};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char byte;
  return recv(fd, &byte, 1, 0) <= 0 && errno != EAGAIN;
}

}  // namespace

TEST(ServerRobustness, GarbageSilentAndSlowClientsDoNotStallACycle) {
  RunningServer s(test_config(50.0), loopback_options(), lambertian_factory(50ms));
  const int port = s.server.port();
  std::atomic<bool> done{false};

  // 1: garbage, again and again (each connection is closed by the server, so reconnect).
  std::thread garbage([&] {
    const char junk[] = "GET / HTTP/1.1\r\nHost: gonio\r\n\r\n\xff\xfe\x00\x01 garbage";
    while (!done) {
      const int fd = raw_connect(port);
      send(fd, junk, sizeof junk, MSG_NOSIGNAL);
      closed_by_server(fd, 200ms);
      close(fd);
    }
  });
  // 2: connects and never sends.
  const int silent = raw_connect(port);
  // 3: slow: a valid request one byte every 20 ms (a frame takes 240 ms to arrive).
  std::atomic<int> slow_replies{0};
  std::thread slow([&] {
    const std::uint8_t request[] = {0x00, 0x07, 0x00, 0x00, 0x00, 0x06, 0x01, 0x04, 0x00, 0x00, 0x00, 0x02};
    while (!done) {
      const int fd = raw_connect(port);
      for (std::uint8_t byte : request) {
        send(fd, &byte, 1, MSG_NOSIGNAL);
        std::this_thread::sleep_for(20ms);
      }
      std::uint8_t reply[64];
      timeval tv{1, 0};
      setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
      if (recv(fd, reply, sizeof reply, 0) == 13 && reply[7] == 0x04) ++slow_replies;
      close(fd);
    }
  });

  // 4: the real work, timing every exchange.
  InstrumentClient client("127.0.0.1:" + std::to_string(port), ClientOptions{.response_timeout = 500ms});
  auto worst = std::chrono::steady_clock::duration::zero();
  const auto t0 = std::chrono::steady_clock::now();
  client.home(5s);
  for (double theta_r : {10.0, 40.0, 70.0}) {
    client.move_to({30, 0, theta_r, 180, 0}, 5s);
    const auto st = client.measure(5s);
    EXPECT_NEAR(st.actual_deg[detector_theta], theta_r, 1e-4);
    for (int i = 0; i < 20; ++i) {
      const auto r0 = std::chrono::steady_clock::now();
      client.read_status();
      worst = std::max(worst, std::chrono::steady_clock::now() - r0);
    }
  }
  const auto cycle = std::chrono::steady_clock::now() - t0;
  done = true;
  garbage.join();
  slow.join();
  EXPECT_LT(cycle, 4s);
  EXPECT_LT(worst, 50ms) << std::chrono::duration<double, std::milli>(worst).count() << " ms";
  EXPECT_EQ(client.read_status().measurement_count, 3u);
  EXPECT_GT(s.server.stats().malformed_frames.load(), 0u);
  EXPECT_GT(slow_replies.load(), 0);
  std::printf("cycle %.0f ms, worst status read %.2f ms, %llu malformed frames dropped\n",
              std::chrono::duration<double, std::milli>(cycle).count(),
              std::chrono::duration<double, std::milli>(worst).count(),
              static_cast<unsigned long long>(s.server.stats().malformed_frames.load()));
  // The silent client is still connected and can still be served.
  const std::uint8_t request[] = {0x00, 0x09, 0x00, 0x00, 0x00, 0x06, 0x01, 0x04, 0x00, 0x00, 0x00, 0x01};
  send(silent, request, sizeof request, MSG_NOSIGNAL);
  std::uint8_t reply[64];
  EXPECT_EQ(recv(silent, reply, sizeof reply, 0), 11);
  close(silent);
}

TEST(ServerRobustness, ConnectionLimitIsEnforced) {
  ServerOptions options = loopback_options();
  options.max_connections = 3;
  RunningServer s(test_config(), options);
  std::vector<std::unique_ptr<InstrumentClient>> clients;
  for (int i = 0; i < 3; ++i) clients.push_back(std::make_unique<InstrumentClient>(s.endpoint()));
  for (auto& c : clients) EXPECT_NO_THROW(c->read_status());
  // The fourth is accepted by the kernel, then closed by the server: its first request fails.
  InstrumentClient fourth(s.endpoint(), ClientOptions{.response_timeout = 300ms});
  EXPECT_THROW(fourth.read_status(), ConnectionError);
  EXPECT_EQ(s.server.stats().refused_connections.load(), 1u);
  clients.pop_back();  // a slot frees up
  std::this_thread::sleep_for(50ms);
  fourth.reconnect();
  EXPECT_NO_THROW(fourth.read_status());
}

TEST(ServerRobustness, PartialFramesAndIdleConnectionsExpire) {
  ServerOptions options = loopback_options();
  options.partial_frame_timeout_s = 0.1;
  options.idle_timeout_s = 0.3;
  RunningServer s(test_config(), options);
  const int partial = raw_connect(s.server.port());
  const std::uint8_t half[] = {0x00, 0x01, 0x00, 0x00, 0x00, 0x06, 0x01};
  send(partial, half, sizeof half, MSG_NOSIGNAL);
  const int idle = raw_connect(s.server.port());
  EXPECT_TRUE(closed_by_server(partial, 400ms));
  EXPECT_TRUE(closed_by_server(idle, 800ms));
  close(partial);
  close(idle);
  EXPECT_EQ(s.server.stats().expired_connections.load(), 2u);
  InstrumentClient client(s.endpoint());  // the server carries on
  EXPECT_NO_THROW(client.read_status());
}

namespace {

// Sends `frame` on a new connection and closes it at once, without reading any answer.
void send_and_close(int port, const std::vector<std::uint8_t>& frame) {
  const int fd = raw_connect(port);
  ASSERT_EQ(send(fd, frame.data(), frame.size(), MSG_NOSIGNAL), static_cast<ssize_t>(frame.size()));
  close(fd);
}

// One Modbus TCP request on `fd`; returns the answer's bytes (empty on timeout or close).
std::vector<std::uint8_t> request_reply(int fd, const std::vector<std::uint8_t>& frame,
                                        std::chrono::milliseconds wait = 1s) {
  send(fd, frame.data(), frame.size(), MSG_NOSIGNAL);
  timeval tv{0, static_cast<suseconds_t>(std::chrono::microseconds(wait).count())};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::uint8_t reply[300];
  const ssize_t n = recv(fd, reply, sizeof reply, 0);
  return n > 0 ? std::vector<std::uint8_t>(reply, reply + n) : std::vector<std::uint8_t>{};
}

const std::vector<std::uint8_t> kReadStatus{0x00, 0x07, 0x00, 0x00, 0x00, 0x06, 0x01, 0x04, 0x00, 0x00, 0x00, 0x01};

}  // namespace

// A peer's EOF must not discard what it sent before it: a server that closes on EOF before
// parsing its buffer never executes a STOP written just before the close (5 of 5 tries here).
TEST(ServerRobustness, AStopSentJustBeforeTheClientClosesIsExecuted) {
  RunningServer s(test_config(1.0));  // real time: the move below takes 0.8 s
  InstrumentClient client(s.endpoint());
  client.set_time_scale(100.0);
  client.home(5s);
  client.set_time_scale(1.0);
  for (int attempt = 0; attempt < 5; ++attempt) {
    // A long move from wherever the last STOP left the arm: ≥ 35° away, ≥ 0.6 s at 90°/s.
    const double target = client.read_status().actual_deg[light_theta] < 45.0 ? 80.0 : 10.0;
    client.write_targets({target, 0, 30, 180, 0});
    client.command(Command::move);
    ASSERT_TRUE(client.read_status().moving());
    send_and_close(s.server.port(), {0x00, 0x09, 0x00, 0x00, 0x00, 0x06, 0x01, 0x06, 0x00, 0x10, 0x00, 0x04});  // STOP
    // Stopping from at most 90°/s at 360°/s² takes 0.25 s and 11.25°.
    const auto rest = client.wait_until([](const InstrumentStatus& st) { return !st.moving(); }, 2s, "rest");
    EXPECT_GT(std::abs(rest.actual_deg[light_theta] - target), 1.0) << "the move completed: STOP was lost";
    EXPECT_EQ(client.read_u16(holding::command), static_cast<std::uint16_t>(Command::stop));
  }
}

TEST(ServerRobustness, AWriteThenCloseIsNeverLost) {
  RunningServer s(test_config(0.0));
  InstrumentClient client(s.endpoint());
  for (std::uint16_t bins = 1; bins <= 40; ++bins) {
    // FC06 hemisphere_theta_bins = bins, then close without waiting for the answer.
    send_and_close(s.server.port(), {0x00, 0x01, 0x00, 0x00, 0x00, 0x06, 0x01, 0x06, 0x00,
                                     static_cast<std::uint8_t>(holding::hemisphere_theta_bins.address), 0x00,
                                     static_cast<std::uint8_t>(bins)});
    std::uint16_t value = 0;
    for (int poll = 0; poll < 100 && value != bins; ++poll) {
      value = client.read_u16(holding::hemisphere_theta_bins);
      if (value != bins) std::this_thread::sleep_for(1ms);
    }
    EXPECT_EQ(value, bins) << "write " << bins << " was lost";
  }
}

TEST(ServerRobustness, AFullTableOfSilentClientsDoesNotLockOutAWorkingOne) {
  RunningServer s;  // 8 connections at most
  std::vector<int> silent;
  for (int i = 0; i < 8; ++i) silent.push_back(raw_connect(s.server.port()));
  std::this_thread::sleep_for(50ms);  // all eight accepted
  const auto t0 = std::chrono::steady_clock::now();
  const int working = raw_connect(s.server.port());
  const auto answer = request_reply(working, kReadStatus);
  const auto served_after = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(answer.size(), 11u);
  EXPECT_LT(served_after, 100ms);
  EXPECT_EQ(s.server.stats().evicted_connections.load(), 1u);
  EXPECT_TRUE(closed_by_server(silent.front(), 200ms)) << "the oldest silent connection makes room";
  for (int fd : silent) close(fd);
  close(working);
}

TEST(ServerRobustness, ActiveClientsKeepTheirSlotsAndTheLongestIdleOneMakesRoom) {
  ServerOptions options = loopback_options();
  options.max_connections = 3;
  options.evict_idle_after_s = 0.3;
  RunningServer s(test_config(), options);
  std::vector<int> clients;
  for (int i = 0; i < 3; ++i) {
    clients.push_back(raw_connect(s.server.port()));
    ASSERT_EQ(request_reply(clients.back(), kReadStatus).size(), 11u);
  }
  // All three have just been served: a fourth is refused, none evicted.
  const int early = raw_connect(s.server.port());
  EXPECT_TRUE(closed_by_server(early, 300ms));
  close(early);
  EXPECT_EQ(s.server.stats().refused_connections.load(), 1u);
  // Once they are idle long enough, the one idle longest (client 0) is evicted for a new one.
  std::this_thread::sleep_for(350ms);
  ASSERT_EQ(request_reply(clients[1], kReadStatus).size(), 11u);
  ASSERT_EQ(request_reply(clients[2], kReadStatus).size(), 11u);
  const int late = raw_connect(s.server.port());
  EXPECT_EQ(request_reply(late, kReadStatus).size(), 11u);
  EXPECT_TRUE(closed_by_server(clients[0], 200ms));
  EXPECT_EQ(request_reply(clients[1], kReadStatus).size(), 11u);
  EXPECT_EQ(s.server.stats().evicted_connections.load(), 1u);
  for (int fd : clients) close(fd);
  close(late);
}

TEST(ServerRobustness, AConnectionThatNeverSendsARequestExpiresEarly) {
  ServerOptions options = loopback_options();
  options.first_request_timeout_s = 0.2;  // idle_timeout_s stays 300 s
  RunningServer s(test_config(), options);
  const int never = raw_connect(s.server.port());
  const int served = raw_connect(s.server.port());
  ASSERT_EQ(request_reply(served, kReadStatus).size(), 11u);
  EXPECT_TRUE(closed_by_server(never, 600ms));
  EXPECT_FALSE(closed_by_server(served, 100ms));
  EXPECT_EQ(request_reply(served, kReadStatus).size(), 11u);
  close(never);
  close(served);
}

TEST(ServerRobustness, UnitIdZeroAndFFAreTheServerItselfOnTcp) {
  RunningServer s;
  const int fd = raw_connect(s.server.port());
  for (std::uint8_t unit : {0x00, 0x01, 0xFF}) {
    std::vector<std::uint8_t> request = kReadStatus;
    request[6] = unit;
    const auto answer = request_reply(fd, request);
    ASSERT_EQ(answer.size(), 11u) << "unit " << int(unit);
    EXPECT_EQ(answer[6], unit);
    EXPECT_EQ(answer[7], 0x04);
  }
  std::vector<std::uint8_t> other = kReadStatus;
  other[6] = 0x02;
  const auto refused = request_reply(fd, other);
  ASSERT_EQ(refused.size(), 9u);
  EXPECT_EQ(refused[7], 0x84);
  EXPECT_EQ(refused[8], 0x0B);
  close(fd);
}

TEST(ServerRobustness, FunctionCodesWithTheTopBitSetAreIllegalFunctions) {
  RunningServer s;
  const int fd = raw_connect(s.server.port());
  for (int function : {0x80, 0x81, 0x83, 0xAB, 0xFF}) {
    std::vector<std::uint8_t> request = kReadStatus;
    request[7] = static_cast<std::uint8_t>(function);
    const auto answer = request_reply(fd, request);
    ASSERT_EQ(answer.size(), 9u) << std::hex << function;
    EXPECT_EQ(answer[7], function) << "the function byte is echoed with its top bit (already) set";
    EXPECT_EQ(answer[8], 0x01) << "illegal function";
  }
  close(fd);
}
