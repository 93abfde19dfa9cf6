#include "campaign/journal.h"

#include "campaign/checksum.h"

#include <fmt/format.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <random>
#include <variant>
#include <array>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace gonio::campaign {
namespace {

constexpr std::string_view kFormat = "gonio-campaign-journal";
constexpr int kVersion = 1;
// A line is exactly kPrefix + 8 hex digits + kMiddle + record + "}".
constexpr std::string_view kPrefix = R"({"crc32":")";
constexpr std::string_view kMiddle = R"(","record":)";

[[noreturn]] void fail_errno(const std::string& what, const std::filesystem::path& file) {
  throw std::runtime_error(fmt::format("{}: {}: {}", file.string(), what, std::strerror(errno)));
}

void fsync_directory(const std::filesystem::path& file) {
  const std::filesystem::path directory = file.parent_path().empty() ? "." : file.parent_path();
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) fail_errno("cannot open directory to fsync", directory);
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) fail_errno("fsync of directory failed", directory);
}

std::string journal_line(const nlohmann::json& record) {
  const std::string text = record.dump();
  return fmt::format("{}{:08x}{}{}}}\n", kPrefix, crc32(text), kMiddle, text);
}

// The record of one line, or why the line is bad.
std::variant<nlohmann::json, std::string> parse_line(std::string_view line) {
  const std::size_t head = kPrefix.size() + 8 + kMiddle.size();
  if (line.size() < head + 2 || line.substr(0, kPrefix.size()) != kPrefix ||
      line.substr(kPrefix.size() + 8, kMiddle.size()) != kMiddle || line.back() != '}')
    return std::string("malformed line");
  const std::string_view text = line.substr(head, line.size() - head - 1);
  std::uint32_t stored = 0;
  const std::string hex(line.substr(kPrefix.size(), 8));
  char* end = nullptr;
  stored = std::uint32_t(std::strtoul(hex.c_str(), &end, 16));
  if (end != hex.c_str() + 8) return std::string("malformed checksum");
  if (crc32(text) != stored) return std::string("checksum mismatch");
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& error) {
    return fmt::format("record is not JSON ({})", error.what());
  }
}

double number_or_nan(const nlohmann::json& record, const char* key) {
  const auto it = record.find(key);
  return (it == record.end() || it->is_null()) ? std::numeric_limits<double>::quiet_NaN() : it->get<double>();
}

double now_unix_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

nlohmann::json to_json(const PointResult& r) {
  nlohmann::json record = {
      {"type", "point"}, {"index", r.index}, {"status", r.status}, {"rays", r.rays}, {"time", r.time_unix_s},
      {"extra", r.extra}};
  for (const MeasuredField& field : kMeasuredFields) {
    const double value = r.measured.*field.member;
    record[field.name] = std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
  }
  return record;
}

PointResult point_result_from_json(const nlohmann::json& record) {
  PointResult r;
  r.index = record.at("index").get<std::size_t>();
  r.status = record.at("status").get<std::string>();
  for (const MeasuredField& field : kMeasuredFields)
    r.measured.*field.member = number_or_nan(record, field.name);  // a key missing from the record: NaN
  r.rays = record.at("rays").get<std::uint64_t>();
  r.time_unix_s = record.at("time").get<double>();
  r.extra = record.value("extra", nlohmann::json(nullptr));
  return r;
}

JournalContents load_journal(const std::filesystem::path& file) {
  const std::string bytes = read_file_bytes(file);
  JournalContents contents;
  std::size_t offset = 0;
  int line_number = 0;
  bool have_header = false;
  while (offset < bytes.size()) {
    ++line_number;
    const std::size_t newline = bytes.find('\n', offset);
    const bool last = newline == std::string::npos || newline + 1 == bytes.size();
    const std::string_view line(bytes.data() + offset,
                                (newline == std::string::npos ? bytes.size() : newline) - offset);
    auto parsed = newline == std::string::npos
                      ? std::variant<nlohmann::json, std::string>(std::string("line not terminated"))
                      : parse_line(line);
    if (auto* why = std::get_if<std::string>(&parsed)) {
      if (!last)
        throw std::runtime_error(fmt::format("{}:{}: corrupt journal line ({})", file.string(), line_number, *why));
      contents.torn_tail = fmt::format("{}:{}: last line ignored ({}; an interrupted write)", file.string(),
                                       line_number, *why);
      break;
    }
    const nlohmann::json& record = std::get<nlohmann::json>(parsed);
    auto fail = [&](const std::string& what) {
      throw std::runtime_error(fmt::format("{}:{}: {}", file.string(), line_number, what));
    };
    try {
      const std::string type = record.at("type").get<std::string>();
      if (!have_header) {
        if (type != "header" || record.at("format").get<std::string>() != kFormat)
          fail("not a gonio campaign journal (no header on line 1)");
        if (record.at("version").get<int>() != kVersion)
          fail(fmt::format("journal format version {} (this gonio reads {})", record.at("version").dump(), kVersion));
        contents.header.campaign_file = record.at("campaign_file").get<std::string>();
        contents.header.campaign_sha256 = record.at("campaign_sha256").get<std::string>();
        contents.header.run_uid = record.at("run_uid").get<std::string>();
        contents.header.start_time_unix_s = record.at("start_time").get<double>();
        have_header = true;
      } else if (type == "point") {
        PointResult result = point_result_from_json(record);
        const std::size_t index = result.index;
        if (!contents.results.emplace(index, std::move(result)).second)
          fail(fmt::format("point {} recorded twice", index));
      } else if (type == "reference") {
        contents.references.push_back(record.at("reference"));
      } else {
        fail(fmt::format("unknown record type '{}'", type));
      }
    } catch (const nlohmann::json::exception& error) {
      fail(fmt::format("bad journal record ({})", error.what()));
    }
    offset = newline + 1;
    contents.valid_bytes = offset;
  }
  if (!have_header) throw std::runtime_error(fmt::format("{}:1: empty journal (no header)", file.string()));
  return contents;
}

Journal Journal::create(const std::filesystem::path& file, JournalHeader header) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) fail_errno("cannot create journal", file);
  Journal journal(file, fd);
  journal.append_record({{"type", "header"},
                         {"format", kFormat},
                         {"version", kVersion},
                         {"campaign_file", header.campaign_file},
                         {"campaign_sha256", header.campaign_sha256},
                         {"run_uid", header.run_uid},
                         {"start_time", header.start_time_unix_s}});
  fsync_directory(file);  // the new directory entry is durable too
  return journal;
}

Journal Journal::resume(const std::filesystem::path& file, const std::filesystem::path& campaign_file,
                        const std::string& campaign_sha256, JournalContents& contents) {
  contents = load_journal(file);
  if (contents.header.campaign_sha256 != campaign_sha256)
    throw std::runtime_error(fmt::format(
        "{}: the campaign file given, {} (sha256 {}), is not the one this journal was written for, {} (sha256 {}): "
        "their contents differ; refusing to resume (--out starts a new run elsewhere)",
        file.string(), campaign_file.string(), campaign_sha256, contents.header.campaign_file,
        contents.header.campaign_sha256));
  const int fd = ::open(file.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) fail_errno("cannot open journal", file);
  Journal journal(file, fd);
  if (contents.torn_tail) {
    // Cut the torn line away, or the next append would glue onto it.
    if (::ftruncate(fd, off_t(contents.valid_bytes)) != 0 || ::fsync(fd) != 0)
      fail_errno("cannot truncate the torn last line", file);
  }
  return journal;
}

Journal::Journal(Journal&& other) noexcept
    : path_(std::move(other.path_)),
      fd_(other.fd_),
      sync_interval_s_(other.sync_interval_s_),
      unsynced_(other.unsynced_),
      last_sync_(other.last_sync_),
      statistics_(other.statistics_) {
  other.fd_ = -1;
}

Journal& Journal::operator=(Journal&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = other.fd_;
    sync_interval_s_ = other.sync_interval_s_;
    unsynced_ = other.unsynced_;
    last_sync_ = other.last_sync_;
    statistics_ = other.statistics_;
    other.fd_ = -1;
  }
  return *this;
}

Journal::~Journal() {
  if (fd_ < 0) return;
  if (unsynced_) ::fsync(fd_);  // best effort: a destructor cannot report; sync() can
  ::close(fd_);
}

void Journal::sync() {
  if (!unsynced_) return;
  const auto started = std::chrono::steady_clock::now();
  if (::fsync(fd_) != 0) fail_errno("journal fsync failed", path_);
  last_sync_ = std::chrono::steady_clock::now();
  unsynced_ = false;
  ++statistics_.fsyncs;
  statistics_.fsync_s += std::chrono::duration<double>(last_sync_ - started).count();
}

void Journal::append(const PointResult& result) { append_record(to_json(result)); }

void Journal::append_reference(const nlohmann::json& reference) {
  append_record({{"type", "reference"}, {"reference", reference}, {"time", now_unix_s()}});
}

void Journal::append_record(const nlohmann::json& record) {
  const auto started = std::chrono::steady_clock::now();
  const std::string line = journal_line(record);
  std::size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_errno("journal write failed", path_);
    }
    written += std::size_t(n);
  }
  ++statistics_.appends;
  statistics_.write_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  unsynced_ = true;
  if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_sync_).count() >= sync_interval_s_) sync();
}

std::string new_run_uid() {
  std::random_device device;
  std::array<std::uint8_t, 16> bytes{};
  for (auto& b : bytes) b = std::uint8_t(device());
  bytes[6] = std::uint8_t((bytes[6] & 0x0F) | 0x40);  // version 4
  bytes[8] = std::uint8_t((bytes[8] & 0x3F) | 0x80);  // RFC 4122 variant
  std::string text;
  for (std::size_t i = 0; i < 16; ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) text += '-';
    text += fmt::format("{:02x}", bytes[i]);
  }
  return text;
}

}  // namespace gonio::campaign
