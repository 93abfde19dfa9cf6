// The same reads and writes through two independent Modbus implementations: mbpoll (C, the
// Debian package) and python3-pymodbus 3.0 under Debian's /usr/bin/python3 (not the pyenv
// interpreter first on PATH), against the in-process server on an ephemeral port.
#include "devices/modbus_client.h"
#include "test_doubles.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <regex>
#include <sys/wait.h>

using namespace gonio::devices;
using namespace gonio::devices::testing;
using namespace std::chrono_literals;

namespace {

struct Output {
  int status;
  std::string out;
};

Output run(const std::string& command) {
  Output r{-1, ""};
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) r.out.append(buffer, n);
  const int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// mbpoll's "[ADDR]: VALUE" lines.
std::map<int, std::string> mbpoll_values(const std::string& out) {
  std::map<int, std::string> values;
  const std::regex line(R"(\[(\d+)\]:\s+(\S+))");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), line); it != std::sregex_iterator(); ++it)
    values[std::stoi((*it)[1])] = (*it)[2];
  return values;
}

std::string mbpoll(int port, const std::string& args) {
  return "mbpoll -m tcp -p " + std::to_string(port) + " -a 1 -0 -1 " + args;
}

}  // namespace

TEST(IndependentClients, Mbpoll) {
  ASSERT_TRUE(std::filesystem::exists("/usr/bin/mbpoll")) << "mbpoll is in .ci/debian-packages.txt";
  RunningServer s(test_config(0.0));
  const int port = s.server.port();
  // Write two float targets (holding 0-3) with -B (big-endian words), read them back.
  Output w = run(mbpoll(port, "-t 4:float -B -r 0 127.0.0.1 40.5 12.25"));
  ASSERT_EQ(w.status, 0) << w.out;
  Output r = run(mbpoll(port, "-t 4:float -B -r 0 -c 2 127.0.0.1"));
  ASSERT_EQ(r.status, 0) << r.out;
  auto v = mbpoll_values(r.out);
  EXPECT_EQ(v[0], "40.5") << r.out;
  EXPECT_EQ(v[2], "12.25") << r.out;
  InstrumentClient client(s.endpoint());
  EXPECT_EQ(client.read_f32(holding::light_theta_target), 40.5f);
  // The command register as a 16-bit int: HOME, then the input registers.
  w = run(mbpoll(port, "-t 4 -r 16 127.0.0.1 3"));
  ASSERT_EQ(w.status, 0) << w.out;
  r = run(mbpoll(port, "-t 3 -r 0 -c 2 127.0.0.1"));
  ASSERT_EQ(r.status, 0) << r.out;
  v = mbpoll_values(r.out);
  EXPECT_EQ(v[0], std::to_string(status_bit::ready | status_bit::homed)) << r.out;
  EXPECT_EQ(v[1], "0") << r.out;
  r = run(mbpoll(port, "-t 3:float -B -r 2 -c 5 127.0.0.1"));
  ASSERT_EQ(r.status, 0) << r.out;
  v = mbpoll_values(r.out);
  EXPECT_EQ(v[2], "30") << r.out;   // light θ at home
  EXPECT_EQ(v[8], "180") << r.out;  // detector φ at home
  EXPECT_EQ(client.read_status().actual_deg[detector_phi], 180.0);
  // Exceptions reach mbpoll as failures with the Modbus text.
  r = run(mbpoll(port, "-t 4 -r 23 127.0.0.1"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("Illegal data address"), std::string::npos) << r.out;
  r = run(mbpoll(port, "-t 4:float -B -r 0 127.0.0.1 95"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("Illegal data value"), std::string::npos) << r.out;
  r = run(mbpoll(port, "-t 0 -r 0 127.0.0.1"));  // coils
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("Illegal function"), std::string::npos) << r.out;
}

TEST(IndependentClients, Pymodbus) {
  ASSERT_TRUE(std::filesystem::exists("/usr/bin/python3"));
  RunningServer s(test_config(0.0));
  const Output r = run("/usr/bin/python3 " GONIO_SOURCE_DIR "/tests/devices/pymodbus_client.py 127.0.0.1 " +
                    std::to_string(s.server.port()));
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  EXPECT_EQ(j["write_targets"], 0);
  EXPECT_EQ(j["write_wavelength"], 0);
  EXPECT_EQ(j["write_rays"], 0);
  EXPECT_EQ(j["home"], 0);
  const auto h = j["holding_floats"].get<std::vector<double>>();
  ASSERT_EQ(h.size(), 6u);
  EXPECT_EQ(h[0], 40.0);
  EXPECT_EQ(h[1], 10.0);
  EXPECT_EQ(h[2], 25.0);
  EXPECT_EQ(h[3], 200.0);
  EXPECT_EQ(h[4], 15.0);
  EXPECT_FLOAT_EQ(h[5], 632.8f);
  EXPECT_EQ(j["rays"], 123456);
  EXPECT_EQ(j["aperture"], 2.0);
  EXPECT_EQ(j["command"], 3);
  EXPECT_EQ(j["status"], status_bit::ready | status_bit::homed);
  EXPECT_EQ(j["alarm"], 0);  // read before the refused writes below
  const auto a = j["actual"].get<std::vector<double>>();
  EXPECT_EQ(a[0], 30.0);
  EXPECT_EQ(a[3], 180.0);
  EXPECT_EQ(j["count"], 0);
  EXPECT_EQ(j["exc_unmapped"], 2);
  EXPECT_EQ(j["exc_split"], 2);
  EXPECT_EQ(j["exc_nan"], 3);
  EXPECT_EQ(j["exc_horizon"], 3);
  EXPECT_EQ(j["exc_unknown_command"], 3);
  EXPECT_EQ(j["exc_function"], 1);
  // The tally block of a 3 x 4 hemispherical exposure of the ρ = 0.8 diffuser: f = ρ/π in every bin.
  EXPECT_EQ(j["exc_no_tally"], 2);
  EXPECT_EQ(j["write_bins"], 0);
  EXPECT_EQ(j["measure_hemisphere"], 0);
  EXPECT_EQ(j["result_kind"], static_cast<int>(ResultKind::hemisphere));
  EXPECT_EQ(j["tally_bins"], nlohmann::json::array({3, 4}));
  const auto tally = j["tally_brdf"].get<std::vector<double>>();
  ASSERT_EQ(tally.size(), 12u);
  for (double f : tally) EXPECT_FLOAT_EQ(f, static_cast<float>(0.8 / gonio::kPi));
  for (double u : j["tally_stderr"].get<std::vector<double>>()) EXPECT_EQ(u, 0.0);
  EXPECT_EQ(j["exc_past_tally"], 2);
  EXPECT_EQ(j["server_id"], s.server.server_id());
  EXPECT_EQ(j["server_id_byte"], kServerIdByte);
  EXPECT_EQ(j["run_indicator"], 0xFF);
  // What pymodbus wrote, the library client reads.
  InstrumentClient client(s.endpoint());
  EXPECT_FLOAT_EQ(client.read_f32(holding::wavelength_nm), 632.8f);
  EXPECT_EQ(client.read_status().alarm, AlarmCode::blocked_geometry);  // the θ = 95° write
}
