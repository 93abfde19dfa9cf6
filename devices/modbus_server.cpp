#include "devices/modbus_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace gonio::devices {
namespace {

constexpr int kMbapLength = 7;  // transaction id, protocol id, length, unit id
constexpr int kMaxAdu = MODBUS_TCP_MAX_ADU_LENGTH;

std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }

// The instrument with its backend, timing the backend's construction (the tracer builds its scene
// there) for the backend_build_time_us register.
std::unique_ptr<Instrument> make_timed_instrument(const InstrumentConfig& config,
                                                  const MeasurementBackendFactory& factory) {
  const auto started = std::chrono::steady_clock::now();
  auto backend = factory(config);
  const double build_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return std::make_unique<Instrument>(config, std::move(backend), build_time_s);
}

std::string peer_name(int fd) {
  sockaddr_in addr{};
  socklen_t len = sizeof addr;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return "?";
  char text[INET_ADDRSTRLEN] = "?";
  inet_ntop(AF_INET, &addr.sin_addr, text, sizeof text);
  return fmt::format("{}:{}", text, ntohs(addr.sin_port));
}

// The Modbus CRC-16 (polynomial 0xA001 reflected, initial 0xFFFF), as it stands on the line:
// low byte first, so be16() of the two trailing bytes reads it byte-swapped; swap it back.
std::uint16_t modbus_crc16(const std::uint8_t* bytes, int length) {
  std::uint16_t crc = 0xFFFF;
  for (int i = 0; i < length; ++i) {
    crc ^= bytes[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc & 1) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001) : crc >> 1;
  }
  return static_cast<std::uint16_t>((crc << 8) | (crc >> 8));
}

// The length of the RTU request frame at the start of `bytes` (`available` of them) when its
// function code tells it (unit, function, data, CRC); 0 while too few bytes are in to tell, or for
// a function whose frame only the line's silence ends.
int rtu_request_length(const std::uint8_t* bytes, int available) {
  if (available < 2) return 0;
  switch (bytes[1]) {
    case 0x01: case 0x02: case 0x03: case 0x04: case 0x05: case 0x06: return 8;
    case 0x0F: case 0x10: return available >= 7 ? 9 + bytes[6] : 0;  // byte count at offset 6
    case 0x11: return 4;
    case 0x16: return 10;
    case 0x17: return available >= 11 ? 13 + bytes[10] : 0;  // write byte count at offset 10
    default: return 0;
  }
}

constexpr int kRtuByteTimeoutMs = 50;  // a pause this long ends a frame (a partial one is dropped)
constexpr int kRtuSilenceMs = 20;      // after a broken frame: skip bytes until the line is this quiet

// Waits up to `timeout_ms` for the line to become readable; false on silence.
bool rtu_bytes_within(int fd, int timeout_ms) {
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, timeout_ms);
    if (ready < 0 && errno == EINTR) continue;  // a signal is not the line's silence
    return ready > 0;
  }
}

// Appends what the line holds now to `buffer` (the device is non-blocking); false on an error.
bool read_rtu_bytes(int fd, std::vector<std::uint8_t>& buffer) {
  std::uint8_t chunk[MODBUS_RTU_MAX_ADU_LENGTH];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK;
    if (n == 0) return false;
    buffer.insert(buffer.end(), chunk, chunk + n);
    if (n < static_cast<ssize_t>(sizeof chunk)) return true;
  }
}

// Whether the request whose PDU starts at `pdu` is an FC06/FC10 write touching the fault
// registers (`pdu_length` bounds what may be read: the frame has not been validated yet).
bool writes_fault_registers(const std::uint8_t* pdu, int pdu_length) {
  if (pdu_length < 5) return false;  // function, address and a value or count
  const int function = pdu[0], address = be16(pdu + 1);
  const int count = function == MODBUS_FC_WRITE_SINGLE_REGISTER ? 1 : be16(pdu + 3);
  if (function != MODBUS_FC_WRITE_SINGLE_REGISTER && function != MODBUS_FC_WRITE_MULTIPLE_REGISTERS) return false;
  return address + count > holding::fault_first && address < holding::table_size;
}

}  // namespace

ServerOptions ServerOptions::from_config(const InstrumentConfig& config) {
  ServerOptions o;
  o.bind_address = config.modbus.bind_address;
  o.port = config.modbus.port;
  o.unit_id = config.modbus.unit_id;
  o.max_connections = config.modbus.max_connections;
  o.idle_timeout_s = config.modbus.idle_timeout_s;
  o.rtu_baud = config.modbus.rtu_baud;
  return o;
}

ModbusServer::ModbusServer(const InstrumentConfig& config, const MeasurementBackendFactory& backend_factory,
                           ServerOptions options)
    : options_(std::move(options)),
      instrument_(make_timed_instrument(config, backend_factory)),
      bank_(*instrument_, options_.fault_injection) {
  server_id_ = fmt::format("{} (gonio {}), backend {}", config.name, GONIO_VERSION, instrument_->backend_name());
  if (server_id_.size() > 240) server_id_.resize(240);  // the byte count is one byte
  if (pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error("modbus server: pipe2 failed");
  mapping_ = modbus_mapping_new_start_address(0, 0, 0, 0, 0, holding::table_size, 0, tally::input_space);
  if (!mapping_) throw std::runtime_error("modbus server: cannot allocate the register mapping");

  if (tcp()) {
    in_addr parsed{};
    if (inet_pton(AF_INET, options_.bind_address.c_str(), &parsed) != 1)
      throw std::runtime_error(
          fmt::format("modbus server: bind address '{}' is not an IPv4 address", options_.bind_address));
    ctx_ = modbus_new_tcp(options_.bind_address.c_str(), options_.port);
    if (!ctx_) throw std::runtime_error(fmt::format("modbus server: modbus_new_tcp: {}", modbus_strerror(errno)));
    listen_fd_ = modbus_tcp_listen(ctx_, std::max(1, options_.max_connections));
    if (listen_fd_ < 0)
      throw std::runtime_error(fmt::format("modbus server: cannot listen on {}:{}: {}", options_.bind_address,
                                           options_.port, modbus_strerror(errno)));
    fcntl(listen_fd_, F_SETFD, FD_CLOEXEC);
    sockaddr_in bound{};
    socklen_t len = sizeof bound;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &len);
    port_ = ntohs(bound.sin_port);
    spdlog::info("modbus server: listening on {}:{} (unit id {}, at most {} connections), {}", options_.bind_address,
                 port_, options_.unit_id, options_.max_connections, server_id_);
  } else {
    ctx_ = modbus_new_rtu(options_.rtu_device.c_str(), options_.rtu_baud, 'N', 8, 1);
    if (!ctx_)
      throw std::runtime_error(
          fmt::format("modbus server: modbus_new_rtu({}): {}", options_.rtu_device, modbus_strerror(errno)));
    modbus_set_slave(ctx_, options_.unit_id);
    if (modbus_connect(ctx_) != 0)
      throw std::runtime_error(
          fmt::format("modbus server: cannot open serial device {}: {}", options_.rtu_device, modbus_strerror(errno)));
    auto connection = std::make_unique<Connection>();
    connection->fd = modbus_get_socket(ctx_);
    connection->peer = options_.rtu_device;
    connection->last_activity = clock::now();
    connections_.push_back(std::move(connection));
    spdlog::info("modbus server: RTU on {} at {} baud 8N1 (unit id {}), {}", options_.rtu_device, options_.rtu_baud,
                 options_.unit_id, server_id_);
  }
}

ModbusServer::~ModbusServer() {
  stop();
  for (auto& c : connections_)
    if (tcp() && c->fd >= 0) ::close(c->fd);
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (ctx_) {
    if (!tcp()) modbus_close(ctx_);
    modbus_free(ctx_);
  }
  if (mapping_) modbus_mapping_free(mapping_);
  for (int fd : wake_pipe_)
    if (fd >= 0) ::close(fd);
}

void ModbusServer::start() { thread_ = std::thread([this] { run(); }); }

void ModbusServer::request_stop() {
  stop_requested_ = true;
  const char byte = 'x';
  [[maybe_unused]] auto ignored = ::write(wake_pipe_[1], &byte, 1);
}

void ModbusServer::stop() {
  request_stop();
  if (thread_.joinable()) thread_.join();
}

void ModbusServer::run() {
  while (!stop_requested_) {
    // poll(), not select(): a descriptor number past FD_SETSIZE must not corrupt memory.
    std::vector<pollfd> watched{{wake_pipe_[0], POLLIN, 0}};
    if (listen_fd_ >= 0) watched.push_back({listen_fd_, POLLIN, 0});
    std::vector<Connection*> watched_connections;
    auto now = clock::now();
    auto wake_at = now + std::chrono::milliseconds(100);  // housekeeping tick
    for (auto& c : connections_) {
      if (!c->deferred_frame.empty()) {
        wake_at = std::min(wake_at, c->deferred_until);
        continue;  // one request at a time per connection: hold its later bytes
      }
      if (c->peer_closed) continue;
      watched.push_back({c->fd, POLLIN, 0});
      watched_connections.push_back(c.get());
    }
    const auto wait = std::chrono::ceil<std::chrono::milliseconds>(std::max(wake_at - now, clock::duration::zero()));
    const int ready = ::poll(watched.data(), watched.size(), static_cast<int>(wait.count()));
    if (ready < 0) {
      if (errno == EINTR) continue;
      spdlog::error("modbus server: poll: {}", std::strerror(errno));
      break;
    }
    if (watched[0].revents & POLLIN) {
      char drain[64];
      while (::read(wake_pipe_[0], drain, sizeof drain) > 0) {
      }
    }
    if (stop_requested_) break;
    const std::size_t first_connection = listen_fd_ >= 0 ? 2 : 1;
    for (std::size_t i = 0; i < watched_connections.size(); ++i) {
      Connection& c = *watched_connections[i];
      if (c.closed || !(watched[first_connection + i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      if (tcp())
        read_connection(c);
      else
        serve_rtu_line(c);
    }
    // New connections after the reads: an eviction never closes a connection whose bytes are in.
    if (listen_fd_ >= 0 && (watched[1].revents & POLLIN)) accept_connection();
    now = clock::now();
    for (auto& c : connections_) {
      if (c->closed) continue;
      if (!c->deferred_frame.empty() && now >= c->deferred_until) {
        std::vector<std::uint8_t> frame;
        frame.swap(c->deferred_frame);
        handle_request(*c, frame.data(), static_cast<int>(frame.size()));
        if (tcp() && !c->closed) read_connection(*c);  // requests that queued up meanwhile
        continue;
      }
      if (!tcp() || !c->deferred_frame.empty()) continue;  // a held-back request is not a stuck frame
      if (!c->buffer.empty() &&
          now - c->partial_since > std::chrono::duration<double>(options_.partial_frame_timeout_s)) {
        ++stats_.expired_connections;
        close_connection(*c, fmt::format("incomplete frame for more than {} s", options_.partial_frame_timeout_s));
      } else if (!c->sent_a_request &&
                 now - c->accepted_at > std::chrono::duration<double>(options_.first_request_timeout_s)) {
        ++stats_.expired_connections;
        close_connection(
            *c, fmt::format("no complete request within {} s of connecting", options_.first_request_timeout_s));
      } else if (options_.idle_timeout_s > 0 &&
                 now - c->last_activity > std::chrono::duration<double>(options_.idle_timeout_s)) {
        ++stats_.expired_connections;
        close_connection(*c, fmt::format("silent for more than {} s", options_.idle_timeout_s));
      }
    }
    std::erase_if(connections_, [](const auto& c) { return c->closed; });
  }
  spdlog::info("modbus server: stopped ({} requests, {} exceptions, {} malformed frames dropped)",
               stats_.requests.load(), stats_.exceptions.load(), stats_.malformed_frames.load());
}

void ModbusServer::accept_connection() {
  const int fd = accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (fd < 0) return;
  const std::string peer = peer_name(fd);
  const auto now = clock::now();
  auto open = std::count_if(connections_.begin(), connections_.end(), [](const auto& c) { return !c->closed; });
  if (open >= options_.max_connections) {
    Connection* victim = eviction_candidate(now);
    if (!victim) {
      ++stats_.refused_connections;
      spdlog::warn("modbus server: refused connection from {}: limit of {} connections reached, all of them active",
                   peer, options_.max_connections);
      ::close(fd);
      return;
    }
    ++stats_.evicted_connections;
    close_connection(*victim, victim->sent_a_request
                                  ? fmt::format("evicted for {}: idle for {:.1f} s with the table full", peer,
                                                std::chrono::duration<double>(now - victim->last_activity).count())
                                  : fmt::format("evicted for {}: no complete request since it connected", peer));
    --open;
  }
  ++stats_.accepted_connections;
  auto connection = std::make_unique<Connection>();
  connection->fd = fd;
  connection->peer = peer;
  connection->accepted_at = connection->last_activity = now;
  spdlog::info("modbus server: connection from {} ({} of {})", peer, open + 1, options_.max_connections);
  connections_.push_back(std::move(connection));
}

ModbusServer::Connection* ModbusServer::eviction_candidate(clock::time_point now) {
  Connection* never_sent = nullptr;
  Connection* longest_idle = nullptr;
  for (auto& c : connections_) {
    if (c->closed || !c->deferred_frame.empty()) continue;  // a held-back request still has to run
    if (!c->sent_a_request) {
      if (!never_sent || c->accepted_at < never_sent->accepted_at) never_sent = c.get();
    } else if (!longest_idle || c->last_activity < longest_idle->last_activity) {
      longest_idle = c.get();
    }
  }
  if (never_sent) return never_sent;
  if (longest_idle && now - longest_idle->last_activity >= std::chrono::duration<double>(options_.evict_idle_after_s))
    return longest_idle;
  return nullptr;
}

void ModbusServer::close_connection(Connection& connection, const std::string& why) {
  if (connection.closed) return;
  spdlog::info("modbus server: closing connection {}: {}", connection.peer, why);
  ::close(connection.fd);
  connection.closed = true;
}

void ModbusServer::read_connection(Connection& c) {
  std::uint8_t chunk[1024];
  std::string closed_because = "closed by the peer";
  while (!c.peer_closed) {
    const ssize_t n = ::recv(c.fd, chunk, sizeof chunk, 0);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {  // EOF or a reset: what arrived before it is still executed
      if (n < 0) closed_because = std::strerror(errno);
      c.peer_closed = true;
      break;
    }
    if (c.buffer.empty()) c.partial_since = clock::now();
    c.last_activity = clock::now();
    c.buffer.insert(c.buffer.end(), chunk, chunk + n);
    if (c.buffer.size() > 4 * kMaxAdu) break;  // the rest waits for the next round
  }
  execute_buffered_frames(c);
  if (c.closed || !c.deferred_frame.empty()) return;  // a held-back request runs first
  if (c.peer_closed)
    close_connection(c, c.buffer.empty() ? closed_because : closed_because + ", in the middle of a frame");
  else if (!c.can_reply)
    close_connection(c, "the peer no longer takes answers");
}

void ModbusServer::execute_buffered_frames(Connection& c) {
  // Whole MBAP frames: protocol id 0, length = unit id + PDU (2 .. 254 bytes).
  std::size_t offset = 0;
  while (!c.closed && c.deferred_frame.empty() && c.buffer.size() - offset >= kMbapLength) {
    const std::uint8_t* frame = c.buffer.data() + offset;
    const int protocol = be16(frame + 2), length = be16(frame + 4);
    if (protocol != 0 || length < 2 || length > kMaxAdu - 6) {
      ++stats_.malformed_frames;
      return close_connection(c, fmt::format("malformed frame (protocol id {}, length {}): dropped", protocol, length));
    }
    const std::size_t size = 6 + static_cast<std::size_t>(length);
    if (c.buffer.size() - offset < size) break;
    c.sent_a_request = true;
    dispatch(c, frame, static_cast<int>(size));
    offset += size;
  }
  if (c.closed) return;
  c.buffer.erase(c.buffer.begin(), c.buffer.begin() + static_cast<std::ptrdiff_t>(offset));
  if (offset > 0 && !c.buffer.empty()) c.partial_since = clock::now();
}

void ModbusServer::serve_rtu_line(Connection& c) {
  // Framed here rather than by modbus_receive: after a request addressed to another unit,
  // libmodbus reads the next frame as that unit's answer ("confirmation to ignore"), so a request
  // to an absent unit made it swallow the next request addressed to this one.
  if (!read_rtu_bytes(c.fd, c.buffer)) {
    spdlog::warn("modbus server: RTU line {}: {}", c.peer, std::strerror(errno));
    std::this_thread::sleep_for(std::chrono::milliseconds(kRtuByteTimeoutMs));  // no busy loop on a dead line
  }
  c.last_activity = clock::now();
  while (!c.buffer.empty()) {
    const int length = rtu_request_length(c.buffer.data(), static_cast<int>(c.buffer.size()));
    if (length == 0 || static_cast<int>(c.buffer.size()) < length) {
      if (c.buffer.size() < MODBUS_RTU_MAX_ADU_LENGTH && rtu_bytes_within(c.fd, kRtuByteTimeoutMs)) {
        if (!read_rtu_bytes(c.fd, c.buffer)) break;
        continue;
      }
      // Silence (or a full frame's worth of bytes): what is in is the whole frame, or a broken one.
      std::vector<std::uint8_t> frame;
      frame.swap(c.buffer);
      serve_rtu_frame(c, frame);
      continue;
    }
    const std::vector<std::uint8_t> frame(c.buffer.begin(), c.buffer.begin() + length);
    c.buffer.erase(c.buffer.begin(), c.buffer.begin() + length);
    serve_rtu_frame(c, frame);
  }
}

void ModbusServer::serve_rtu_frame(Connection& c, const std::vector<std::uint8_t>& frame) {
  const int length = static_cast<int>(frame.size());
  if (length < 4 || modbus_crc16(frame.data(), length - 2) != be16(frame.data() + length - 2)) {
    ++stats_.malformed_frames;
    spdlog::warn("modbus server: RTU frame of {} bytes dropped: {}", length, length < 4 ? "too short" : "bad CRC");
    // Nothing after a broken frame can be framed: skip it up to the line's silence.
    do c.buffer.clear();
    while (rtu_bytes_within(c.fd, kRtuSilenceMs) && read_rtu_bytes(c.fd, c.buffer));
    c.buffer.clear();
    return;
  }
  if (frame[0] != options_.unit_id && frame[0] != 0) return;  // another unit's traffic on the line
  dispatch(c, frame.data(), length);
}

void ModbusServer::dispatch(Connection& c, const std::uint8_t* frame, int length) {
  // A write to the fault registers themselves is never dropped, delayed or refused by them, so a
  // client can always clear what it set.
  if (!bank_.fault_injection() ||
      writes_fault_registers(frame + modbus_get_header_length(ctx_), pdu_length(length)))
    return handle_request(c, frame, length);
  ReplyFaults& faults = bank_.faults();
  if (faults.drop_next_requests > 0) {
    --faults.drop_next_requests;
    spdlog::info("modbus server: fault injection: request from {} dropped unanswered", c.peer);
    return;
  }
  if (faults.delay_next_reply_ms > 0) {
    spdlog::info("modbus server: fault injection: request from {} held back {} ms", c.peer, faults.delay_next_reply_ms);
    c.deferred_frame.assign(frame, frame + length);
    c.deferred_until = clock::now() + std::chrono::milliseconds(faults.delay_next_reply_ms);
    faults.delay_next_reply_ms = 0;
    return;
  }
  if (faults.exception_count > 0 && faults.exception_code > 0) {
    --faults.exception_count;
    reply_exception(c, frame, static_cast<ModbusException>(faults.exception_code), "fault injection");
    return;
  }
  handle_request(c, frame, length);
}

bool ModbusServer::reply_exception(Connection& c, const std::uint8_t* frame, ModbusException code,
                                   const std::string& why) {
  ++stats_.exceptions;
  const int function = frame[modbus_get_header_length(ctx_)];
  spdlog::info("modbus server: {} <- exception {:02X} ({}) to function {:02X}: {}", c.peer, static_cast<int>(code),
               exception_text(static_cast<int>(code)), function, why);
  // The exception's function byte is the request's with its top bit set; a request whose code
  // already has it (0x80-0xFF, reserved for exception responses) is echoed unchanged.
  return send_pdu(c, frame, {static_cast<std::uint8_t>(function | 0x80), static_cast<std::uint8_t>(code)});
}

bool ModbusServer::reply_server_id(Connection& c, const std::uint8_t* frame) {
  std::vector<std::uint8_t> pdu{MODBUS_FC_REPORT_SLAVE_ID, static_cast<std::uint8_t>(2 + server_id_.size()),
                                kServerIdByte, 0xFF};
  pdu.insert(pdu.end(), server_id_.begin(), server_id_.end());
  return send_pdu(c, frame, pdu);
}

bool ModbusServer::send_pdu(Connection& c, const std::uint8_t* frame, const std::vector<std::uint8_t>& pdu) {
  if (!c.can_reply) return false;
  const std::uint8_t unit = frame[modbus_get_header_length(ctx_) - 1];
  if (!tcp()) {
    if (unit == 0) return true;  // an RTU broadcast is never answered
    std::vector<std::uint8_t> raw{unit};
    raw.insert(raw.end(), pdu.begin(), pdu.end());
    modbus_set_socket(ctx_, c.fd);
    return modbus_send_raw_request(ctx_, raw.data(), static_cast<int>(raw.size())) > 0;  // appends the CRC
  }
  // TCP: libmodbus' raw sender would not echo the transaction id, so write the MBAP header here.
  const std::size_t length = pdu.size() + 1;  // unit id + PDU
  std::vector<std::uint8_t> adu{frame[0], frame[1], 0, 0, static_cast<std::uint8_t>(length >> 8),
                                static_cast<std::uint8_t>(length & 0xff), unit};
  adu.insert(adu.end(), pdu.begin(), pdu.end());
  if (::send(c.fd, adu.data(), adu.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(adu.size())) {
    send_failed(c, std::strerror(errno));
    return false;
  }
  return true;
}

bool ModbusServer::reply(Connection& c, const std::uint8_t* frame, int length) {
  if (!c.can_reply) return false;
  modbus_set_socket(ctx_, c.fd);
  if (modbus_reply(ctx_, frame, length, mapping_) >= 0) return true;
  if (tcp()) send_failed(c, modbus_strerror(errno));
  return false;
}

void ModbusServer::send_failed(Connection& c, const std::string& why) {
  // The request has been executed; only its answer is lost. Requests already buffered behind it
  // still run (read_connection closes the connection once they have).
  if (c.can_reply) spdlog::info("modbus server: cannot answer {} ({}): later requests run unanswered", c.peer, why);
  c.can_reply = false;
}

void ModbusServer::handle_request(Connection& c, const std::uint8_t* frame, int length) {
  ++stats_.requests;
  const int header = modbus_get_header_length(ctx_);
  const int pdu_length = this->pdu_length(length);
  const int unit = frame[header - 1];
  // TCP: a directly addressed server also answers unit id 0 and 0xFF (Modbus TCP implementation
  // guide, 4.4.2); pymodbus' Report Server ID sends 0.
  if (tcp() && unit != options_.unit_id && unit != 0xFF && unit != 0) {
    reply_exception(c, frame, static_cast<ModbusException>(0x0B),
                    fmt::format("unit id {} is not {}", unit, options_.unit_id));
    return;
  }
  const int function = frame[header];
  const std::uint8_t* data = frame + header + 1;
  const auto malformed = [&](const char* what) {
    ++stats_.malformed_frames;
    if (tcp())
      close_connection(c, fmt::format("malformed function {:02X} request ({}): dropped", function, what));
    else
      spdlog::warn("modbus server: malformed RTU function {:02X} request ({}): dropped", function, what);
  };
  std::optional<BankError> error;
  switch (function) {
    case MODBUS_FC_READ_HOLDING_REGISTERS:
    case MODBUS_FC_READ_INPUT_REGISTERS: {
      if (pdu_length != 5) return malformed("length");
      const int address = be16(data), count = be16(data + 2);
      const bool holding = function == MODBUS_FC_READ_HOLDING_REGISTERS;
      std::uint16_t* table = holding ? mapping_->tab_registers : mapping_->tab_input_registers;
      error = bank_.read(holding ? RegisterTable::holding : RegisterTable::input, address, count, table + address);
      spdlog::debug("modbus server: {} FC{:02X} read {} x{}", c.peer, function, address, count);
      break;
    }
    case MODBUS_FC_WRITE_SINGLE_REGISTER: {
      if (pdu_length != 5) return malformed("length");
      const std::uint16_t value = be16(data + 2);
      error = bank_.write(be16(data), 1, &value);
      spdlog::debug("modbus server: {} FC06 write {} = {}", c.peer, be16(data), value);
      break;
    }
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS: {
      if (pdu_length < 6) return malformed("length");
      const int address = be16(data), count = be16(data + 2), bytes = data[4];
      if (bytes != 2 * count || pdu_length != 6 + bytes) {
        error =
            BankError{ModbusException::illegal_data_value, fmt::format("FC10 quantity {} with {} bytes", count, bytes)};
        break;
      }
      std::vector<std::uint16_t> values(count);
      for (int i = 0; i < count; ++i) values[i] = be16(data + 5 + 2 * i);
      error = bank_.write(address, count, values.data());
      spdlog::debug("modbus server: {} FC10 write {} x{}", c.peer, address, count);
      break;
    }
    case MODBUS_FC_REPORT_SLAVE_ID:
      if (pdu_length != 1) return malformed("length");
      reply_server_id(c, frame);
      return;
    default:
      error =
          BankError{ModbusException::illegal_function, fmt::format("function code {:02X} is not supported", function)};
  }
  if (error) {
    reply_exception(c, frame, error->exception, error->reason);
    return;
  }
  reply(c, frame, length);
}

}  // namespace gonio::devices
