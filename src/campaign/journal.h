#pragma once
// The campaign journal: checkpoint and resume. An append-only JSON-lines file; each line is
//   {"crc32":"xxxxxxxx","record":{...}}
// with the CRC-32 of the record's exact bytes. Every append is one write() before it returns, so a
// finished point survives a SIGKILL of the campaign (the kernel holds the bytes) before the next
// one starts. fsync() makes it survive a power loss too: after every append by default, or at most
// once per sync interval (group commit, set_sync_interval) and on sync() and destruction; a power
// loss then costs at most the points of the last interval, which a resume measures again with the
// same seeds and so the same bytes. The file's directory is fsynced when the journal is created.
// A SIGKILL mid-write can only leave a torn (or checksum-failing) LAST line: loading ignores it and
// says so, resuming truncates it away. A bad line anywhere else is corruption and an error naming
// FILE:LINE.
//
// Line 1 is the header (campaign file, its SHA-256, run uid and start time); then one "point"
// record per finished point, and "reference" records for reference measurements.
#include "devices/measurement_backend.h"

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace gonio::campaign {

// What the runner read back for one point.
struct PointResult {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  std::size_t index = 0;     // PlannedPoint::index
  std::string status = "ok"; // "ok" or "failed:<reason>" (skips come from the plan)
  devices::MeasurementResult measured{kNaN, kNaN, kNaN};  // the instrument's result registers; NaN: not read
  std::uint64_t rays = 0;
  double time_unix_s = 0.0;        // when the result was read
  nlohmann::json extra = nullptr;  // anything else worth keeping (e.g. a hemispherical tally)
};

// One measured quantity as the journal, results.csv and the run record name it.
struct MeasuredField {
  const char* name;
  double devices::MeasurementResult::*member;
  const char* source;  // the run record's data key: where the value comes from
  const char* units;   // and its units
};

// The quantities a point keeps, in results.csv's column order: a new quantity is one row here.
// detector_signal is not kept: it is cosine_corrected_brdf · solid_angle_sr.
inline constexpr std::array<MeasuredField, 8> kMeasuredFields{{
    {"brdf", &devices::MeasurementResult::brdf, "instrument:brdf", "1/sr"},
    {"brdf_stderr", &devices::MeasurementResult::brdf_stderr, "instrument:brdf_stderr", "1/sr"},
    {"cosine_corrected_brdf", &devices::MeasurementResult::cosine_corrected_brdf, "instrument:detector_signal",
     "1/sr"},
    {"single_bounce_brdf", &devices::MeasurementResult::single_bounce_brdf, "measurement:single_bounce", "1/sr"},
    {"multiple_bounce_brdf", &devices::MeasurementResult::multiple_bounce_brdf, "measurement:multiple_bounce",
     "1/sr"},
    {"single_bounce_brdf_stderr", &devices::MeasurementResult::single_bounce_brdf_stderr,
     "measurement:single_bounce", "1/sr"},
    {"multiple_bounce_brdf_stderr", &devices::MeasurementResult::multiple_bounce_brdf_stderr,
     "measurement:multiple_bounce", "1/sr"},
    {"solid_angle_sr", &devices::MeasurementResult::solid_angle_sr, "instrument:detector_aperture_deg", "sr"},
}};

nlohmann::json to_json(const PointResult& result);  // NaN ↔ null
PointResult point_result_from_json(const nlohmann::json& record);

struct JournalHeader {
  std::string campaign_file;
  std::string campaign_sha256;
  std::string run_uid;           // the run record's start uid, stable across resumes
  double start_time_unix_s = 0;  // when the journal was created
};

struct JournalContents {
  JournalHeader header;
  std::map<std::size_t, PointResult> results;  // by point index
  std::vector<nlohmann::json> references;      // reference measurements, in order
  std::optional<std::string> torn_tail;        // set: the last line was torn or corrupt and is ignored (why)
  std::uint64_t valid_bytes = 0;               // length of the file up to the last good line
};

// Reads a journal. Throws std::runtime_error "FILE:LINE: …" for a corrupt line before the last,
// a missing or bad header, or a point recorded twice.
JournalContents load_journal(const std::filesystem::path& file);

// What the journal's appends cost.
struct JournalStatistics {
  std::uint64_t appends = 0, fsyncs = 0;
  double write_s = 0.0, fsync_s = 0.0;
};

class Journal {
 public:
  // A new journal for a campaign; refuses to overwrite an existing file.
  static Journal create(const std::filesystem::path& file, JournalHeader header);
  // Reopens an existing journal to continue it: refuses (std::runtime_error naming the journal,
  // the campaign file it was written for, `campaign_file` and both hashes) one whose campaign
  // hash differs from `campaign_sha256`, and truncates a torn last line. `contents` receives
  // what it already holds.
  static Journal resume(const std::filesystem::path& file, const std::filesystem::path& campaign_file,
                        const std::string& campaign_sha256, JournalContents& contents);

  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&& other) noexcept;
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;
  ~Journal();

  // Written on return (SIGKILL-safe); fsynced too unless within the sync interval of the last
  // fsync. Throws std::runtime_error on any I/O error.
  void append(const PointResult& result);
  void append_reference(const nlohmann::json& reference);
  // Group commit: fsync at most once per `interval` (0, the default: after every append).
  void set_sync_interval(double interval_s) { sync_interval_s_ = interval_s; }
  // fsync now if an append is not yet synced.
  void sync();
  const JournalStatistics& statistics() const { return statistics_; }

  const std::filesystem::path& path() const { return path_; }

 private:
  Journal(std::filesystem::path path, int fd) : path_(std::move(path)), fd_(fd) {}
  void append_record(const nlohmann::json& record);

  std::filesystem::path path_;
  int fd_ = -1;
  double sync_interval_s_ = 0.0;
  bool unsynced_ = false;
  std::chrono::steady_clock::time_point last_sync_{};
  JournalStatistics statistics_;
};

// A fresh run uid (random UUID version 4 text).
std::string new_run_uid();

}  // namespace gonio::campaign
