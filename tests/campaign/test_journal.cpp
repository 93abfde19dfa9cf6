// The journal: durable appends, torn last lines ignored, corruption elsewhere refused, and a
// journal of another campaign never resumed. Checksums against their published test vectors.
#include "campaign/checksum.h"
#include "campaign/journal.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace gonio::campaign {
namespace {

using ::testing::HasSubstr;

// The check values of the CRC catalogue (CRC-32/ISO-HDLC) and FIPS 180-2 appendix B.
TEST(Checksum, Crc32CheckValue) {
  EXPECT_EQ(crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(crc32(""), 0u);
}

TEST(Checksum, Sha256TestVectors) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

class JournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() /
                 ("gonio_test_journal_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(directory_);
    std::filesystem::create_directories(directory_);
    file_ = directory_ / "journal.jsonl";
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  static JournalHeader header() { return {"configs/x.toml", std::string(64, 'a'), new_run_uid(), 1700000000.5}; }
  static PointResult result(std::size_t index) {
    PointResult r;
    r.index = index;
    r.measured.brdf = 0.1 * double(index + 1);
    r.measured.brdf_stderr = 1e-3;
    r.measured.cosine_corrected_brdf = 0.05;
    r.measured.single_bounce_brdf = 0.08;
    r.measured.multiple_bounce_brdf = 0.02;
    r.measured.solid_angle_sr = 3.8e-3;
    r.rays = 1000 + index;
    r.time_unix_s = 1700000001.25 + double(index);
    return r;
  }
  void append_bytes(const std::string& bytes) const { std::ofstream(file_, std::ios::app | std::ios::binary) << bytes; }
  std::string read() const { return read_file_bytes(file_); }
  void write(const std::string& bytes) const { std::ofstream(file_, std::ios::trunc | std::ios::binary) << bytes; }

  std::filesystem::path directory_, file_;
};

// Every measured quantity a point keeps (kMeasuredFields) goes into the journal and comes back exactly.
TEST_F(JournalTest, EveryMeasuredFieldRoundTrips) {
  PointResult written = result(3);
  for (std::size_t k = 0; k < kMeasuredFields.size(); ++k)
    written.measured.*kMeasuredFields[k].member = 0.1 * double(k) + 1.0 / 3.0;  // distinct, not short decimals
  {
    Journal journal = Journal::create(file_, header());
    journal.append(written);
  }
  const PointResult& read_back = load_journal(file_).results.at(3);
  for (const MeasuredField& field : kMeasuredFields) {
    SCOPED_TRACE(field.name);
    EXPECT_EQ(read_back.measured.*field.member, written.measured.*field.member);
  }
}

// The record's bytes: the journal format does not drift (keys sorted, NaN as null, shortest doubles).
TEST_F(JournalTest, APointRecordHasItsFixedForm) {
  PointResult r = result(1);
  r.measured.multiple_bounce_brdf_stderr = std::nan("");
  r.measured.single_bounce_brdf_stderr = 0.004;
  EXPECT_EQ(to_json(r).dump(),
            R"({"brdf":0.2,"brdf_stderr":0.001,"cosine_corrected_brdf":0.05,"extra":null,"index":1,)"
            R"("multiple_bounce_brdf":0.02,"multiple_bounce_brdf_stderr":null,"rays":1001,)"
            R"("single_bounce_brdf":0.08,"single_bounce_brdf_stderr":0.004,"solid_angle_sr":0.0038,"status":"ok",)"
            R"("time":1700000002.25,"type":"point"})");
}

TEST_F(JournalTest, AppendAndLoad) {
  const JournalHeader h = header();
  {
    Journal journal = Journal::create(file_, h);
    journal.append(result(0));
    PointResult failed = result(2);
    failed.status = "failed:alarm 2 (blocked geometry)";
    failed.measured.brdf = std::nan("");
    failed.extra = {{"note", "kept"}};
    journal.append(failed);
    journal.append_reference({{"kind", "direct beam"}, {"signal", 1.0}});
  }
  const JournalContents contents = load_journal(file_);
  EXPECT_EQ(contents.header.run_uid, h.run_uid);
  EXPECT_EQ(contents.header.campaign_sha256, h.campaign_sha256);
  EXPECT_EQ(contents.header.start_time_unix_s, h.start_time_unix_s);
  EXPECT_FALSE(contents.torn_tail);
  ASSERT_EQ(contents.results.size(), 2u);
  const PointResult& first = contents.results.at(0);
  EXPECT_EQ(first.measured.brdf, 0.1);  // doubles survive exactly
  EXPECT_EQ(first.rays, 1000u);
  EXPECT_EQ(first.time_unix_s, 1700000001.25);
  EXPECT_EQ(first.status, "ok");
  const PointResult& second = contents.results.at(2);
  EXPECT_TRUE(std::isnan(second.measured.brdf));
  EXPECT_EQ(second.status, "failed:alarm 2 (blocked geometry)");
  EXPECT_EQ(second.extra["note"], "kept");
  ASSERT_EQ(contents.references.size(), 1u);
  EXPECT_EQ(contents.references[0]["kind"], "direct beam");
  // One JSON object per line.
  std::istringstream lines(read());
  std::string line;
  int count = 0;
  while (std::getline(lines, line)) {
    EXPECT_NO_THROW((void)nlohmann::json::parse(line));
    ++count;
  }
  EXPECT_EQ(count, 4);
}

TEST_F(JournalTest, CreateRefusesToOverwrite) {
  Journal::create(file_, header());
  EXPECT_THROW(Journal::create(file_, header()), std::runtime_error);
}

TEST_F(JournalTest, TornLastLineIsIgnoredReportedAndCutOnResume) {
  const JournalHeader h = header();
  {
    Journal journal = Journal::create(file_, h);
    journal.append(result(0));
    journal.append(result(1));
  }
  const std::string complete = read();
  // A SIGKILL in the middle of the third write: half a line, no newline.
  {
    JournalContents ignored;
    Journal journal = Journal::resume(file_, "c.toml", h.campaign_sha256, ignored);
    journal.append(result(2));
  }
  const std::string with_third = read();
  write(with_third.substr(0, complete.size() + (with_third.size() - complete.size()) / 2));

  const JournalContents loaded = load_journal(file_);
  EXPECT_EQ(loaded.results.size(), 2u);
  ASSERT_TRUE(loaded.torn_tail);
  EXPECT_THAT(*loaded.torn_tail, HasSubstr("journal.jsonl:4: last line ignored"));

  // Resuming cuts the torn line so the next append starts on a clean line.
  JournalContents contents;
  {
    Journal journal = Journal::resume(file_, "c.toml", h.campaign_sha256, contents);
    EXPECT_EQ(read(), complete);
    journal.append(result(2));
  }
  EXPECT_TRUE(contents.torn_tail);
  EXPECT_EQ(read(), with_third);
  const JournalContents after = load_journal(file_);
  EXPECT_EQ(after.results.size(), 3u);
  EXPECT_FALSE(after.torn_tail);
}

TEST_F(JournalTest, CorruptCompleteLastLineIsTreatedAsTorn) {
  {
    Journal journal = Journal::create(file_, header());
    journal.append(result(0));
  }
  std::string bytes = read();
  bytes[bytes.size() - 10] ^= 0x01;  // a flipped bit inside the last record
  write(bytes);
  const JournalContents loaded = load_journal(file_);
  EXPECT_TRUE(loaded.results.empty());
  ASSERT_TRUE(loaded.torn_tail);
  EXPECT_THAT(*loaded.torn_tail, HasSubstr("checksum mismatch"));
}

TEST_F(JournalTest, CorruptMiddleLineIsAnErrorNamingItsLine) {
  {
    Journal journal = Journal::create(file_, header());
    for (std::size_t i = 0; i < 3; ++i) journal.append(result(i));
  }
  std::string bytes = read();
  // Line 3 (the second point): change one digit of its BRDF.
  std::size_t line_start = 0;
  for (int line = 1; line < 3; ++line) line_start = bytes.find('\n', line_start) + 1;
  const std::size_t digit = bytes.find("\"brdf\":0.2", line_start) + 9;
  bytes[digit] = '3';
  write(bytes);
  try {
    load_journal(file_);
    FAIL() << "a corrupt middle line was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("journal.jsonl:3: corrupt journal line (checksum mismatch)"));
  }
  // A line of garbage followed by a good line: refused, naming the garbage's line.
  const std::filesystem::path other = directory_ / "b.jsonl";
  {
    Journal journal = Journal::create(other, header());
    journal.append(result(0));
  }
  const std::string good = read_file_bytes(other);
  const std::string last_line = good.substr(good.find('\n') + 1);
  std::ofstream(other, std::ios::app) << "garbage\n" << last_line;
  try {
    load_journal(other);
    FAIL() << "garbage in the middle was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("b.jsonl:3: corrupt journal line (malformed line)"));
  }
}

TEST_F(JournalTest, ResumeRefusesAnotherCampaign) {
  Journal::create(file_, header());
  JournalContents contents;
  try {
    Journal::resume(file_, "other.toml", std::string(64, 'b'), contents);
    FAIL() << "resumed a journal of another campaign";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr(file_.string() + ": the campaign file given, other.toml (sha256 bbbb"));
    EXPECT_THAT(error.what(), HasSubstr("is not the one this journal was written for, " + header().campaign_file));
  }
}

TEST_F(JournalTest, PointRecordedTwiceIsAnError) {
  {
    Journal journal = Journal::create(file_, header());
    journal.append(result(4));
    journal.append(result(4));
    journal.append(result(5));
  }
  EXPECT_THROW(load_journal(file_), std::runtime_error);
}

TEST_F(JournalTest, NotAJournal) {
  write("hello\nworld\n");
  EXPECT_THROW(load_journal(file_), std::runtime_error);
  write("");
  EXPECT_THROW(load_journal(file_), std::runtime_error);
}

TEST(RunUid, IsAVersion4Uuid) {
  const std::string uid = new_run_uid();
  ASSERT_EQ(uid.size(), 36u);
  EXPECT_EQ(uid[14], '4');
  EXPECT_NE(uid, new_run_uid());
}

}  // namespace
}  // namespace gonio::campaign
