// `gonio serve` as users run it: a child process on a free port, driven over Modbus TCP, stopped
// cleanly by SIGTERM and SIGINT; a bad profile is a usage error naming file:line and key.
#include "common/run_gonio.h"
#include "devices/modbus_client.h"
#include "devices/register_map.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <thread>

using namespace gonio::devices;
using namespace std::chrono_literals;

namespace {

struct ServeProcess {
  explicit ServeProcess(std::vector<std::string> args) {
    int out[2];
    EXPECT_EQ(pipe(out), 0);
    pid = fork();
    if (pid == 0) {
      dup2(out[1], STDOUT_FILENO);
      dup2(out[1], STDERR_FILENO);
      close(out[0]);
      std::vector<char*> argv{const_cast<char*>(GONIO_BINARY), const_cast<char*>("serve")};
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(GONIO_BINARY, argv.data());
      _exit(127);
    }
    close(out[1]);
    fd = out[0];
  }
  ~ServeProcess() {
    if (pid > 0 && waitpid(pid, nullptr, WNOHANG) == 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    close(fd);
  }
  // Reads output until `pattern` matches (or the deadline passes / the process ends).
  std::smatch wait_for(const std::regex& pattern, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::smatch match;
    while (!std::regex_search(log, match, pattern) && std::chrono::steady_clock::now() < deadline) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      char buffer[1024];
      const ssize_t n = read(fd, buffer, sizeof buffer);
      if (n <= 0) break;
      log.append(buffer, static_cast<std::size_t>(n));
    }
    std::regex_search(log, match, pattern);
    return match;
  }
  // Exit status after waiting at most `timeout`, -1 if still running.
  int exit_status(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < deadline) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        char buffer[1024];  // the rest of the output, up to EOF
        for (ssize_t n; (n = read(fd, buffer, sizeof buffer)) > 0;) log.append(buffer, static_cast<std::size_t>(n));
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(10ms);
    }
    return -1;
  }
  pid_t pid = -1;
  int fd = -1;
  std::string log;
};

}  // namespace

TEST(GonioServe, ServesOverTcpAndStopsOnSigtermAndSigint) {
  for (int signal_number : {SIGTERM, SIGINT}) {
    ServeProcess serve({"--port", "0", "--time-scale", "100"});
    const auto listening = serve.wait_for(std::regex(R"(listening on 127\.0\.0\.1:(\d+))"), 10s);
    ASSERT_FALSE(listening.empty()) << serve.log;
    const std::string endpoint = "127.0.0.1:" + listening[1].str();
    {
      InstrumentClient client(endpoint);
      // The default profile's sample, measured by the tracer backend (devices/detector).
      EXPECT_NE(client.report_server_id().find("tracer (vgroove:distribution=beckmann"), std::string::npos)
          << client.report_server_id();
      client.home(5s);
      client.move_to({30, 0, 45, 180, 0}, 5s);
      const auto st = client.measure(5s);
      EXPECT_EQ(st.measurement_count, 1u);
      EXPECT_GT(st.result.brdf, 0.0);
      EXPECT_GT(st.result.brdf_stderr, 0.0);
      EXPECT_LT(st.result.brdf_stderr, 0.5 * st.result.brdf);
    }
    // Commands and connections are logged.
    EXPECT_FALSE(serve.wait_for(std::regex("instrument: MEASURE at"), 2s).empty()) << serve.log;
    EXPECT_FALSE(serve.wait_for(std::regex("connection from 127\\.0\\.0\\.1"), 2s).empty()) << serve.log;
    kill(serve.pid, signal_number);
    EXPECT_EQ(serve.exit_status(3s), 0) << serve.log;
    EXPECT_NE(serve.log.find(signal_number == SIGTERM ? "SIGTERM received" : "SIGINT received"), std::string::npos)
        << serve.log;
    EXPECT_NE(serve.log.find("modbus server: stopped"), std::string::npos) << serve.log;
  }
}

TEST(GonioServe, BadProfileIsAUsageError) {
  const auto path = std::filesystem::temp_directory_path() / ("gonio_serve_bad_" + std::to_string(getpid()) + ".toml");
  {
    std::ifstream in(GONIO_SOURCE_DIR "/configs/instrument.toml");
    std::string text{std::istreambuf_iterator<char>(in), {}};
    text.replace(text.find("port = 1502"), 11, "port = 1502\nprot = 3");
    std::ofstream(path) << text;
  }
  ServeProcess serve({"--config", path.string()});
  EXPECT_EQ(serve.exit_status(5s), 2) << serve.log;
  EXPECT_NE(serve.log.find(path.string() + ":24: modbus.prot: unknown key"), std::string::npos) << serve.log;
  std::filesystem::remove(path);
}

TEST(GonioServe, ListRegistersPrintsTheMap) {
  const auto run = gonio::testing::run_gonio("serve --list-registers", gonio::testing::Captured::Stdout);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output, register_list_text());
}
