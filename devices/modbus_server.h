#pragma once
// The Modbus face of the instrument: one thread, one select() loop, libmodbus for the protocol.
// TCP: several clients at once; each connection's bytes are buffered without blocking and a
// request is handled only once its whole MBAP frame is in, so a slow, silent or malformed client
// never holds the loop (malformed frames close their connection; partial frames expire).
// Every complete frame received is executed, even when the peer has closed (or reset) the
// connection right after sending it: a STOP sent just before a close is never lost. A full
// connection table never locks out a live client: a new connection evicts one that never sent a
// complete request, or else the longest idle one (ServerOptions::evict_idle_after_s).
// RTU: one serial line (8N1), framed here: by the request's length where its function code
// tells it, else by 50 ms of silence; then the CRC and the unit id decide.
// Every answer comes from RegisterBank; libmodbus' modbus_reply only formats the response.
#include "devices/instrument.h"
#include "devices/measurement_backend.h"
#include "devices/register_bank.h"

#include <modbus.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace gonio::devices {

struct ServerOptions {
  std::string bind_address = "127.0.0.1";
  int port = 1502;  // 0: an ephemeral port (see ModbusServer::port())
  int unit_id = 1;
  int max_connections = 8;
  double idle_timeout_s = 300.0;          // close a connection silent this long (0: never)
  double partial_frame_timeout_s = 0.5;   // close a connection whose frame stays incomplete this long
  double first_request_timeout_s = 10.0;  // close a connection that sent no complete request this long
  // With the table full, a new connection evicts the oldest one that never sent a complete
  // request, else the longest idle one if it has been idle this long; else it is refused.
  double evict_idle_after_s = 1.0;
  // The fault-injection registers (holding 100-104) answer only when this is set
  // (`gonio serve --fault-injection`); otherwise they are unmapped (exception 02).
  bool fault_injection = false;
  std::string rtu_device;                 // non-empty: serve RTU on this serial device instead of TCP
  int rtu_baud = 115200;

  static ServerOptions from_config(const InstrumentConfig& config);
};

struct ServerStats {
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> exceptions{0};
  std::atomic<std::uint64_t> malformed_frames{0};
  std::atomic<std::uint64_t> accepted_connections{0};
  std::atomic<std::uint64_t> refused_connections{0};
  std::atomic<std::uint64_t> expired_connections{0};  // idle or stuck in a partial frame
  std::atomic<std::uint64_t> evicted_connections{0};  // closed to make room for a new one
};

class ModbusServer {
 public:
  // Builds the instrument with the backend the factory makes, and binds (TCP) or opens (RTU) now;
  // throws std::runtime_error naming the address/device on failure.
  ModbusServer(const InstrumentConfig& config, const MeasurementBackendFactory& backend_factory, ServerOptions options);
  ~ModbusServer();
  ModbusServer(const ModbusServer&) = delete;
  ModbusServer& operator=(const ModbusServer&) = delete;

  int port() const { return port_; }  // the bound TCP port (resolves port 0)
  Instrument& instrument() { return *instrument_; }
  const ServerStats& stats() const { return stats_; }
  // What Report Server ID (FC 0x11) returns after the id and run-indicator bytes.
  const std::string& server_id() const { return server_id_; }

  void run();           // serve on the calling thread until request_stop()
  void start();         // run() on a background thread
  void request_stop();  // from any thread (and async-signal-safe: one write() to a pipe)
  void stop();          // request_stop() and join the background thread

 private:
  struct Connection {
    int fd = -1;
    std::string peer;
    std::vector<std::uint8_t> buffer;
    std::chrono::steady_clock::time_point accepted_at, last_activity, partial_since;
    bool sent_a_request = false;  // a complete frame arrived: a live client, not a port scan
    bool peer_closed = false;     // EOF (or a reset) seen: execute what is buffered, then close
    bool can_reply = true;        // false once a send failed: later requests run unanswered
    std::vector<std::uint8_t> deferred_frame;  // fault injection: a request held back
    std::chrono::steady_clock::time_point deferred_until;
    bool closed = false;
  };
  using clock = std::chrono::steady_clock;

  void accept_connection();
  Connection* eviction_candidate(clock::time_point now);  // nullptr: none may be evicted
  void execute_buffered_frames(Connection& connection);
  void read_connection(Connection& connection);
  void serve_rtu_line(Connection& connection);  // every frame the line holds now
  void serve_rtu_frame(Connection& connection, const std::vector<std::uint8_t>& frame);
  void close_connection(Connection& connection, const std::string& why);
  // Fault injection first, then handle_request. `frame` is a whole ADU as libmodbus frames it.
  void dispatch(Connection& connection, const std::uint8_t* frame, int length);
  void handle_request(Connection& connection, const std::uint8_t* frame, int length);
  bool reply_exception(Connection& connection, const std::uint8_t* frame, ModbusException code, const std::string& why);
  bool reply_server_id(Connection& connection, const std::uint8_t* frame);
  // Sends `pdu` (function code first) as the answer to `frame`: the MBAP header echoing the
  // transaction id (TCP) or the unit id and CRC (RTU; nothing for a broadcast).
  bool send_pdu(Connection& connection, const std::uint8_t* frame, const std::vector<std::uint8_t>& pdu);
  // libmodbus' modbus_reply, or a note that the peer can no longer be answered.
  bool reply(Connection& connection, const std::uint8_t* frame, int length);
  void send_failed(Connection& connection, const std::string& why);
  bool tcp() const { return options_.rtu_device.empty(); }
  // The PDU's bytes in a frame of `frame_length`: less the header (MBAP or unit id) and, on RTU,
  // the CRC.
  int pdu_length(int frame_length) const { return frame_length - modbus_get_header_length(ctx_) - (tcp() ? 0 : 2); }

  ServerOptions options_;
  std::unique_ptr<Instrument> instrument_;
  RegisterBank bank_;
  std::string server_id_;
  modbus_t* ctx_ = nullptr;
  modbus_mapping_t* mapping_ = nullptr;
  int listen_fd_ = -1;
  int port_ = 0;
  int wake_pipe_[2] = {-1, -1};
  std::vector<std::unique_ptr<Connection>> connections_;
  ServerStats stats_;
  std::atomic<bool> stop_requested_{false};
  std::thread thread_;
};

}  // namespace gonio::devices
