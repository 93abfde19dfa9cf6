// gonio serve: the mock goniometer in the foreground, over Modbus TCP (or RTU on a serial
// device), until SIGINT or SIGTERM. Register map: devices/REGISTERS.md.
#include "cli/command.h"
#include "cli/option_ranges.h"
#include "core/conventions.h"
#include "devices/detector/tracer_backend.h"
#include "devices/instrument_config.h"
#include "devices/modbus_server.h"
#include "devices/register_map.h"

#include <pthread.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <iostream>
#include <thread>

namespace gonio::cli {
namespace {

using namespace gonio::devices;

// The instrument's detector: the tracer and the instrument equation (devices/detector).
MeasurementBackendFactory measurement_backend_factory() { return tracer_backend_factory(); }

struct ServeOptions {
  std::string config_file;
  std::string bind_address;
  int port = -1;
  double time_scale = -1.0;
  std::string rtu_device;
  bool verbose = false;
  bool fault_injection = false;
  bool list_registers = false;
};

int serve(const ServeOptions& o) {
  if (o.list_registers) {
    std::cout << register_list_text();
    return 0;
  }
  InstrumentConfig config;
  const std::filesystem::path file =
      o.config_file.empty() ? default_instrument_config_path() : std::filesystem::path(o.config_file);
  try {
    config = load_instrument_config(file);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  if (o.time_scale >= 0.0) config.time_scale = o.time_scale;
  ServerOptions options = ServerOptions::from_config(config);
  if (!o.bind_address.empty()) options.bind_address = o.bind_address;
  if (o.port >= 0) options.port = o.port;
  options.rtu_device = o.rtu_device;
  options.fault_injection = o.fault_injection;
  if (o.fault_injection) spdlog::warn("gonio serve: fault injection is on: any client can make this server misbehave");
  if (o.verbose) spdlog::set_level(spdlog::level::debug);

  // SIGINT/SIGTERM are taken by a thread in sigwait(), which only asks the server loop to stop:
  // no work in a signal handler. Blocked before any thread starts, so every thread inherits it.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGUSR1);  // our own wake-up when the server stops by itself
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  std::unique_ptr<ModbusServer> server;
  try {
    server = std::make_unique<ModbusServer>(config, measurement_backend_factory(), options);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  spdlog::info("gonio serve: instrument profile {}, time scale {}", file.string(), config.time_scale);
  std::thread waiter([&] {
    int received = 0;
    sigwait(&signals, &received);
    if (received != SIGUSR1)
      spdlog::info("gonio serve: {} received, stopping", received == SIGINT ? "SIGINT" : "SIGTERM");
    server->request_stop();
  });
  server->run();
  pthread_kill(waiter.native_handle(), SIGUSR1);
  waiter.join();
  return 0;
}

CommandRegistration registration{
    "serve", "Run the mock goniometer as a Modbus server (TCP, or RTU on a serial device) until SIGINT/SIGTERM",
    [](CLI::App& sub) -> Action {
      auto o = std::make_shared<ServeOptions>();
      sub.add_option("--config", o->config_file, "Instrument profile (TOML); default configs/instrument.toml")
          ->check(CLI::ExistingFile);
      sub.add_option("--bind", o->bind_address, "IPv4 address to listen on (default from the profile: 127.0.0.1)");
      sub.add_option("--port", o->port, "TCP port (default from the profile: 1502; 0 picks a free one)")
          ->check(integer_in(0, 65535));
      sub.add_option("--time-scale", o->time_scale, "Simulated time per real second: 1 real time, N faster, 0 instant")
          ->check(number_in({0.0, 1e6}));
      sub.add_option("--rtu", o->rtu_device, "Serve Modbus RTU (8N1) on this serial device instead of TCP");
      sub.add_flag("--verbose", o->verbose, "Log every request");
      sub.add_flag("--fault-injection", o->fault_injection,
                   "Map the fault-injection registers (holding 100-104) for testing clients; off by default");
      sub.add_flag("--list-registers", o->list_registers,
                   "Print the register map (table, address, name, type, access, unit) and exit");
      return [o] { return serve(*o); };
    }};

}  // namespace
}  // namespace gonio::cli
