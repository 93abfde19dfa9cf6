#include "devices/modbus_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace gonio::devices {
namespace {

constexpr int kMbapLength = 7;  // transaction id, protocol id, length, unit id
constexpr int kMaxAdu = MODBUS_TCP_MAX_ADU_LENGTH;

std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }

std::string peer_name(int fd) {
  sockaddr_in addr{};
  socklen_t len = sizeof addr;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return "?";
  char text[INET_ADDRSTRLEN] = "?";
  inet_ntop(AF_INET, &addr.sin_addr, text, sizeof text);
  return fmt::format("{}:{}", text, ntohs(addr.sin_port));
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
      instrument_(std::make_unique<Instrument>(config, backend_factory(config))),
      bank_(*instrument_) {
  server_id_ = fmt::format("{} (gonio {}), backend {}", config.name, GONIO_VERSION, instrument_->backend_name());
  if (server_id_.size() > 240) server_id_.resize(240);  // the byte count is one byte
  if (pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error("modbus server: pipe2 failed");
  mapping_ = modbus_mapping_new_start_address(0, 0, 0, 0, 0, holding::table_size, 0, tally::input_space);
  if (!mapping_) throw std::runtime_error("modbus server: cannot allocate the register mapping");

  if (tcp()) {
    in_addr parsed{};
    if (inet_pton(AF_INET, options_.bind_address.c_str(), &parsed) != 1)
      throw std::runtime_error(fmt::format("modbus server: bind address '{}' is not an IPv4 address", options_.bind_address));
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
    if (!ctx_) throw std::runtime_error(fmt::format("modbus server: modbus_new_rtu({}): {}", options_.rtu_device, modbus_strerror(errno)));
    modbus_set_slave(ctx_, options_.unit_id);
    if (modbus_connect(ctx_) != 0)
      throw std::runtime_error(fmt::format("modbus server: cannot open serial device {}: {}", options_.rtu_device, modbus_strerror(errno)));
    // A partial RTU frame holds the (only) link for at most this long.
    modbus_set_byte_timeout(ctx_, 0, 50'000);
    modbus_set_indication_timeout(ctx_, 0, 50'000);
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
    fd_set readable;
    FD_ZERO(&readable);
    int max_fd = wake_pipe_[0];
    FD_SET(wake_pipe_[0], &readable);
    if (listen_fd_ >= 0) {
      FD_SET(listen_fd_, &readable);
      max_fd = std::max(max_fd, listen_fd_);
    }
    auto now = clock::now();
    auto wake_at = now + std::chrono::milliseconds(100);  // housekeeping tick
    for (auto& c : connections_) {
      if (!c->deferred_frame.empty()) {
        wake_at = std::min(wake_at, c->deferred_until);
        continue;  // one request at a time per connection: hold its later bytes
      }
      FD_SET(c->fd, &readable);
      max_fd = std::max(max_fd, c->fd);
    }
    const auto wait_us = std::chrono::duration_cast<std::chrono::microseconds>(std::max(wake_at - now, clock::duration::zero()));
    timeval timeout{static_cast<time_t>(wait_us.count() / 1'000'000), static_cast<suseconds_t>(wait_us.count() % 1'000'000)};
    const int ready = select(max_fd + 1, &readable, nullptr, nullptr, &timeout);
    if (ready < 0) {
      if (errno == EINTR) continue;
      spdlog::error("modbus server: select: {}", std::strerror(errno));
      break;
    }
    if (FD_ISSET(wake_pipe_[0], &readable)) {
      char drain[64];
      while (::read(wake_pipe_[0], drain, sizeof drain) > 0) {
      }
    }
    if (stop_requested_) break;
    if (listen_fd_ >= 0 && FD_ISSET(listen_fd_, &readable)) accept_connection();
    const std::size_t existing = connections_.size();
    for (std::size_t i = 0; i < existing; ++i) {
      Connection& c = *connections_[i];
      if (c.closed || !c.deferred_frame.empty() || !FD_ISSET(c.fd, &readable)) continue;
      if (tcp())
        read_connection(c);
      else
        serve_rtu_frame(c);
    }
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
      if (!c->buffer.empty() && now - c->partial_since > std::chrono::duration<double>(options_.partial_frame_timeout_s)) {
        ++stats_.expired_connections;
        close_connection(*c, fmt::format("incomplete frame for more than {} s", options_.partial_frame_timeout_s));
      } else if (options_.idle_timeout_s > 0 && now - c->last_activity > std::chrono::duration<double>(options_.idle_timeout_s)) {
        ++stats_.expired_connections;
        close_connection(*c, fmt::format("silent for more than {} s", options_.idle_timeout_s));
      }
    }
    std::erase_if(connections_, [](const auto& c) { return c->closed; });
  }
  spdlog::info("modbus server: stopped ({} requests, {} exceptions, {} malformed frames dropped)", stats_.requests.load(),
               stats_.exceptions.load(), stats_.malformed_frames.load());
}

void ModbusServer::accept_connection() {
  const int fd = accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (fd < 0) return;
  const std::string peer = peer_name(fd);
  const auto open = std::count_if(connections_.begin(), connections_.end(), [](const auto& c) { return !c->closed; });
  if (open >= options_.max_connections) {
    ++stats_.refused_connections;
    spdlog::warn("modbus server: refused connection from {}: limit of {} connections reached", peer, options_.max_connections);
    ::close(fd);
    return;
  }
  ++stats_.accepted_connections;
  auto connection = std::make_unique<Connection>();
  connection->fd = fd;
  connection->peer = peer;
  connection->last_activity = clock::now();
  spdlog::info("modbus server: connection from {} ({} of {})", peer, open + 1, options_.max_connections);
  connections_.push_back(std::move(connection));
}

void ModbusServer::close_connection(Connection& connection, const std::string& why) {
  if (connection.closed) return;
  spdlog::info("modbus server: closing connection {}: {}", connection.peer, why);
  ::close(connection.fd);
  connection.closed = true;
}

void ModbusServer::read_connection(Connection& c) {
  std::uint8_t chunk[1024];
  for (;;) {
    const ssize_t n = ::recv(c.fd, chunk, sizeof chunk, 0);
    if (n == 0) return close_connection(c, "closed by the peer");
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      if (errno == EINTR) continue;
      return close_connection(c, std::strerror(errno));
    }
    if (c.buffer.empty()) c.partial_since = clock::now();
    c.last_activity = clock::now();
    c.buffer.insert(c.buffer.end(), chunk, chunk + n);
    if (c.buffer.size() > 4 * kMaxAdu) break;  // the rest waits for the next round
  }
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
    dispatch(c, frame, static_cast<int>(size));
    offset += size;
  }
  if (c.closed) return;
  c.buffer.erase(c.buffer.begin(), c.buffer.begin() + static_cast<std::ptrdiff_t>(offset));
  if (offset > 0 && !c.buffer.empty()) c.partial_since = clock::now();
}

void ModbusServer::serve_rtu_frame(Connection& c) {
  std::uint8_t frame[MODBUS_RTU_MAX_ADU_LENGTH];
  const int length = modbus_receive(ctx_, frame);
  c.last_activity = clock::now();
  if (length == 0) return;  // addressed to another unit: libmodbus ignores it
  if (length < 0) {
    ++stats_.malformed_frames;
    spdlog::warn("modbus server: RTU frame dropped: {}", modbus_strerror(errno));
    modbus_flush(ctx_);
    return;
  }
  dispatch(c, frame, length);
}

void ModbusServer::dispatch(Connection& c, const std::uint8_t* frame, int length) {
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

bool ModbusServer::reply_exception(Connection& c, const std::uint8_t* frame, ModbusException code, const std::string& why) {
  ++stats_.exceptions;
  spdlog::info("modbus server: {} <- exception {:02X} ({}): {}", c.peer, static_cast<int>(code),
               exception_text(static_cast<int>(code)), why);
  modbus_set_socket(ctx_, c.fd);
  if (modbus_reply_exception(ctx_, frame, static_cast<unsigned>(code)) < 0) {
    if (tcp()) close_connection(c, fmt::format("send failed: {}", modbus_strerror(errno)));
    return false;
  }
  return true;
}

bool ModbusServer::reply_server_id(Connection& c, const std::uint8_t* frame) {
  const int header = modbus_get_header_length(ctx_);
  std::vector<std::uint8_t> pdu{frame[header - 1], MODBUS_FC_REPORT_SLAVE_ID,
                                static_cast<std::uint8_t>(2 + server_id_.size()), kServerIdByte, 0xFF};
  pdu.insert(pdu.end(), server_id_.begin(), server_id_.end());
  modbus_set_socket(ctx_, c.fd);
  if (!tcp()) return modbus_send_raw_request(ctx_, pdu.data(), static_cast<int>(pdu.size())) > 0;
  // TCP: libmodbus' raw sender would not echo the transaction id, so write the MBAP header here.
  std::vector<std::uint8_t> adu{frame[0], frame[1], 0, 0, static_cast<std::uint8_t>(pdu.size() >> 8),
                                static_cast<std::uint8_t>(pdu.size() & 0xff)};
  adu.insert(adu.end(), pdu.begin(), pdu.end());
  if (::send(c.fd, adu.data(), adu.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(adu.size())) {
    close_connection(c, "send failed");
    return false;
  }
  return true;
}

void ModbusServer::handle_request(Connection& c, const std::uint8_t* frame, int length) {
  ++stats_.requests;
  const int header = modbus_get_header_length(ctx_);
  const int pdu_length = length - header - (tcp() ? 0 : 2);  // RTU frames end in a CRC
  const int unit = frame[header - 1];
  if (tcp() && unit != options_.unit_id && unit != 0xFF) {
    reply_exception(c, frame, static_cast<ModbusException>(0x0B), fmt::format("unit id {} is not {}", unit, options_.unit_id));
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
        error = BankError{ModbusException::illegal_data_value, fmt::format("FC10 quantity {} with {} bytes", count, bytes)};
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
      error = BankError{ModbusException::illegal_function, fmt::format("function code {:02X} is not supported", function)};
  }
  if (error) {
    reply_exception(c, frame, error->exception, error->reason);
    return;
  }
  modbus_set_socket(ctx_, c.fd);
  if (modbus_reply(ctx_, frame, length, mapping_) < 0 && tcp())
    close_connection(c, fmt::format("send failed: {}", modbus_strerror(errno)));
}

}  // namespace gonio::devices
