// Load and soak test of `gonio serve` on loopback: a campaign over --connect while 15 other
// clients hammer the server (12 status pollers, one sending garbage, one connecting and staying
// silent, one reconnecting in a loop). The campaign talks through a relay that times each of its
// requests (matched by MBAP transaction id), so the latency reported is the campaign's own.
//
//   load_modbus GONIO_BINARY CAMPAIGN_FILE [--soak-seconds S]
//
// Load: the campaign runs once quiet, once under load; results.csv must be byte-identical.
// Soak (--soak-seconds): the load runs that long with the campaign repeated at time scale 0;
// the server's RSS and open descriptors are sampled every 5 s and must stay flat.
// Exit 0 only when every check holds. Bounded: every loop stops at its deadline.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "../common/loopback.h"
#include "devices/modbus_client.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using gonio::testing::connect_loopback;

namespace {

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Latencies {
  std::mutex mutex;
  std::vector<double> ms;
  void add(double value) {
    std::lock_guard lock(mutex);
    ms.push_back(value);
  }
  std::string summary() {
    std::lock_guard lock(mutex);
    if (ms.empty()) return "no requests";
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    const auto at = [&](double q) {
      return sorted[std::min(sorted.size() - 1, std::size_t(q * double(sorted.size())))];
    };
    char text[160];
    std::snprintf(text, sizeof text, "%zu requests, p50 %.3f ms, p99 %.3f ms, max %.3f ms", sorted.size(), at(0.5),
                  at(0.99), sorted.back());
    return text;
  }
};

// `gonio serve` as a child process, on a free port, its log in a file.
struct ServeProcess {
  ServeProcess(const std::string& gonio, const fs::path& profile, const fs::path& log) {
    pid = fork();
    if (pid == 0) {
      const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, STDOUT_FILENO);
      dup2(out, STDERR_FILENO);
      execl(gonio.c_str(), gonio.c_str(), "serve", "--config", profile.c_str(), "--port", "0", nullptr);
      _exit(127);
    }
    const std::regex listening(R"(listening on 127\.0\.0\.1:(\d+))");
    for (int tries = 0; tries < 200 && port == 0; ++tries) {
      std::this_thread::sleep_for(20ms);
      std::ifstream in(log);
      std::stringstream text;
      text << in.rdbuf();
      std::smatch m;
      const std::string s = text.str();
      if (std::regex_search(s, m, listening)) port = std::stoi(m[1]);
    }
  }
  ~ServeProcess() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
    }
  }
  long rss_kib() const {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(in, line);)
      if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
    return -1;
  }
  long open_descriptors() const {
    long n = 0;
    for ([[maybe_unused]] const auto& entry : fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd")) ++n;
    return n;
  }
  pid_t pid = -1;
  int port = 0;
};

// A TCP relay in front of the server that times every request passing through it.
class TimingRelay {
 public:
  TimingRelay(int upstream_port, Latencies& latencies) : upstream_port_(upstream_port), latencies_(latencies) {
    listen_fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    listen(listen_fd_, 4);
    socklen_t len = sizeof addr;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~TimingRelay() {
    done_ = true;
    thread_.join();
    close(listen_fd_);
  }
  int port() const { return port_; }

 private:
  void run() {
    while (!done_) {
      pollfd p{listen_fd_, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      const int client = accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      const int server = connect_loopback(upstream_port_);
      if (client >= 0 && server >= 0) relay(client, server);
      if (client >= 0) close(client);
      if (server >= 0) close(server);
    }
  }
  // One connection at a time (the campaign's client is one connection).
  void relay(int client, int server) {
    std::map<std::uint16_t, Clock::time_point> sent;
    std::vector<std::uint8_t> from_client, from_server;
    while (!done_) {
      pollfd p[2] = {{client, POLLIN, 0}, {server, POLLIN, 0}};
      if (poll(p, 2, 50) <= 0) continue;
      for (int side = 0; side < 2; ++side) {
        if (!(p[side].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        std::uint8_t chunk[4096];
        const ssize_t n = recv(p[side].fd, chunk, sizeof chunk, 0);
        if (n <= 0) return;
        send(p[1 - side].fd, chunk, static_cast<std::size_t>(n), MSG_NOSIGNAL);
        auto& buffer = side == 0 ? from_client : from_server;
        buffer.insert(buffer.end(), chunk, chunk + n);
        while (buffer.size() >= 6 && buffer.size() >= 6u + ((buffer[4] << 8) | buffer[5])) {
          const std::uint16_t tid = static_cast<std::uint16_t>((buffer[0] << 8) | buffer[1]);
          if (side == 0) {
            sent[tid] = Clock::now();
          } else if (auto it = sent.find(tid); it != sent.end()) {
            latencies_.add(ms_since(it->second));
            sent.erase(it);
          }
          buffer.erase(buffer.begin(), buffer.begin() + 6 + ((buffer[4] << 8) | buffer[5]));
        }
      }
    }
  }
  int upstream_port_, listen_fd_ = -1, port_ = 0;
  Latencies& latencies_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// The 15 other clients, until stop(): counts and latencies of what they were answered.
class LoadMix {
 public:
  LoadMix(int port, int pollers) : port_(port) {
    for (int i = 0; i < pollers; ++i) threads_.emplace_back([this] { poller(); });
    threads_.emplace_back([this] { garbage(); });
    threads_.emplace_back([this] { silent(); });
    threads_.emplace_back([this] { reconnecting(); });
  }
  void stop() {
    done_ = true;
    for (auto& t : threads_) t.join();
    threads_.clear();
  }
  ~LoadMix() {
    if (!threads_.empty()) stop();
  }
  Latencies latencies;
  std::atomic<std::uint64_t> answered{0}, failed{0}, garbage_sent{0}, reconnects{0};

 private:
  void poller() {
    while (!done_) {
      try {
        gonio::devices::InstrumentClient client("127.0.0.1:" + std::to_string(port_),
                                               {.response_timeout = 1000ms, .busy_retries = 0});
        while (!done_) {
          const auto t0 = Clock::now();
          client.read_status();
          latencies.add(ms_since(t0));
          ++answered;
        }
      } catch (const std::exception&) {
        ++failed;
        std::this_thread::sleep_for(10ms);
      }
    }
  }
  void garbage() {
    const char junk[] = "GET / HTTP/1.1\r\nHost: gonio\r\n\r\n\xff\xfe\x00\x01 garbage";
    while (!done_) {
      const int fd = connect_loopback(port_);
      if (fd < 0) continue;
      send(fd, junk, sizeof junk, MSG_NOSIGNAL);
      ++garbage_sent;
      pollfd p{fd, POLLIN, 0};
      poll(&p, 1, 200);  // the server closes it
      close(fd);
    }
  }
  void silent() {
    while (!done_) {  // connects and never sends; reconnects when the server closes it
      const int fd = connect_loopback(port_);
      if (fd < 0) continue;
      char byte;
      while (!done_) {
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, 100) > 0 && recv(fd, &byte, 1, 0) <= 0) break;
      }
      close(fd);
    }
  }
  void reconnecting() {
    const std::uint8_t read_status[] = {0x00, 0x01, 0x00, 0x00, 0x00, 0x06, 0x01, 0x04, 0x00, 0x00, 0x00, 0x01};
    while (!done_) {
      const int fd = connect_loopback(port_);
      if (fd < 0) continue;
      send(fd, read_status, sizeof read_status, MSG_NOSIGNAL);
      std::uint8_t reply[64];
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 1000) > 0 && recv(fd, reply, sizeof reply, 0) == 11) ++reconnects;
      close(fd);
    }
  }
  int port_;
  std::atomic<bool> done_{false};
  std::vector<std::thread> threads_;
};

struct CampaignRun {
  int exit_code = -1;
  double seconds = 0.0;
};

CampaignRun run_campaign(const std::string& gonio, const fs::path& campaign, int port, const fs::path& out) {
  fs::remove_all(out);
  const std::string command = gonio + " campaign " + campaign.string() + " --connect 127.0.0.1:" +
                              std::to_string(port) + " --out " + out.string() + " > " + (out.string() + ".log") +
                              " 2>&1";
  const auto t0 = Clock::now();
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ms_since(t0) / 1000.0};
}

std::string file_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The default profile with room for the 16 clients (and the evicted ones' successors).
fs::path write_profile(const fs::path& directory) {
  std::string text = file_text(fs::path(GONIO_SOURCE_DIR) / "configs" / "instrument.toml");
  text = std::regex_replace(text, std::regex(R"(max_connections = \d+)"), "max_connections = 24");
  const fs::path profile = directory / "instrument.toml";
  std::ofstream(profile) << text;
  return profile;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: load_modbus GONIO_BINARY CAMPAIGN_FILE [--soak-seconds S]\n");
    return 2;
  }
  const std::string gonio = argv[1];
  const fs::path campaign = fs::absolute(argv[2]);
  double soak_seconds = 0.0;
  for (int i = 3; i + 1 < argc; i += 2)
    if (std::string(argv[i]) == "--soak-seconds") soak_seconds = std::stod(argv[i + 1]);
  signal(SIGPIPE, SIG_IGN);
  const fs::path work = fs::temp_directory_path() / ("gonio-load-" + std::to_string(getpid()));
  fs::create_directories(work);
  ServeProcess serve(gonio, write_profile(work), work / "serve.log");
  if (serve.port == 0) {
    std::fprintf(stderr, "gonio serve did not start; its log: %s\n", (work / "serve.log").c_str());
    return 1;
  }
  bool ok = true;
  const auto check = [&ok](bool holds, const std::string& what) {
    std::printf("%s %s\n", holds ? "ok  " : "FAIL", what.c_str());
    ok = ok && holds;
  };

  if (soak_seconds <= 0.0) {
    Latencies quiet_latencies, loaded_latencies;
    CampaignRun quiet, loaded;
    {
      TimingRelay relay(serve.port, quiet_latencies);
      quiet = run_campaign(gonio, campaign, relay.port(), work / "quiet");
    }
    LoadMix load(serve.port, 12);
    const auto t0 = Clock::now();
    {
      TimingRelay relay(serve.port, loaded_latencies);
      loaded = run_campaign(gonio, campaign, relay.port(), work / "loaded");
    }
    const double load_seconds = ms_since(t0) / 1000.0;
    load.stop();
    std::printf("quiet campaign:  %.2f s, %s\n", quiet.seconds, quiet_latencies.summary().c_str());
    std::printf("loaded campaign: %.2f s, %s\n", loaded.seconds, loaded_latencies.summary().c_str());
    std::printf("load: %.0f status reads/s from 12 pollers (%s), %llu reconnect-loop answers, %llu garbage "
                "connections, %llu poller failures\n",
                double(load.answered) / load_seconds, load.latencies.summary().c_str(),
                static_cast<unsigned long long>(load.reconnects.load()),
                static_cast<unsigned long long>(load.garbage_sent.load()),
                static_cast<unsigned long long>(load.failed.load()));
    check(quiet.exit_code == 0 && loaded.exit_code == 0, "both campaigns exit 0");
    const std::string a = file_text(work / "quiet" / "results.csv"), b = file_text(work / "loaded" / "results.csv");
    check(!a.empty() && a == b, "results.csv identical quiet and under load");
    check(load.failed == 0, "no poller was refused or timed out");
  } else {
    LoadMix load(serve.port, 12);
    Latencies campaign_latencies;
    TimingRelay relay(serve.port, campaign_latencies);
    const auto t0 = Clock::now();
    std::vector<std::pair<long, long>> samples;  // RSS KiB, descriptors
    int campaigns = 0, failed_campaigns = 0;
    auto next_sample = Clock::now();
    while (ms_since(t0) < soak_seconds * 1000.0) {
      if (Clock::now() >= next_sample) {
        samples.emplace_back(serve.rss_kib(), serve.open_descriptors());
        std::printf("t = %5.0f s  RSS %ld KiB  descriptors %ld  status reads %llu\n", ms_since(t0) / 1000.0,
                    samples.back().first, samples.back().second,
                    static_cast<unsigned long long>(load.answered.load()));
        std::fflush(stdout);
        next_sample += 5s;
      }
      const CampaignRun run = run_campaign(gonio, campaign, relay.port(), work / "soak");
      ++campaigns;
      if (run.exit_code != 0) ++failed_campaigns;
    }
    load.stop();
    std::printf("soak: %.0f s, %d campaigns (%d failed), campaign requests: %s, pollers: %s\n", ms_since(t0) / 1000.0,
                campaigns, failed_campaigns, campaign_latencies.summary().c_str(), load.latencies.summary().c_str());
    check(failed_campaigns == 0, "every campaign exits 0");
    if (samples.size() >= 4) {
      // After the first quarter (warm-up: the kept trace, allocator pools), flat: the last
      // sample within 10 % (and 4 MiB) of the warm-up's highest, descriptors within 4 of it.
      const std::size_t warm = samples.size() / 4;
      long warm_rss = 0, warm_fds = 0;
      for (std::size_t i = 0; i <= warm; ++i) {
        warm_rss = std::max(warm_rss, samples[i].first);
        warm_fds = std::max(warm_fds, samples[i].second);
      }
      check(samples.back().first <= warm_rss + std::max(warm_rss / 10, 4096L),
            "RSS flat: " + std::to_string(warm_rss) + " KiB after warm-up, " + std::to_string(samples.back().first) +
                " KiB at the end");
      check(samples.back().second <= warm_fds + 4, "descriptors flat: " + std::to_string(warm_fds) +
                                                       " after warm-up, " + std::to_string(samples.back().second) +
                                                       " at the end");
    }
  }
  fs::remove_all(work);
  return ok ? 0 : 1;
}
