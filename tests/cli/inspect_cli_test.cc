// `articula inspect` on real session files: counts, rate, gaps, rig, and bad input.
#include <cstring>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "pipeline/io/mcap_records.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/default_rig.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

namespace fs = std::filesystem;
using ::articula::testing::CountLines;
using ::articula::testing::RunCli;

// 200 Hz frames with sequences 0..99 except 40-42 and 70 (4 frames dropped).
std::string WriteSessionWithGaps(const fs::path& dir) {
  io::RigDescription rig;
  rig.rig_id = "rig-7";
  rig.calibration = sim::DefaultRigCalibration();
  rig.codec.name = "ps3+2";
  const std::string path = (dir / "gaps.mcap").string();
  io::mcap::WriterOptions o = io::SessionWriterOptions();
  o.chunk_size = 64 * 1024;
  auto w = io::SessionWriter::Create(path, rig, o);
  EXPECT_TRUE(w) << w.message();
  for (int i = 0; i < 100; ++i) {
    if ((i >= 40 && i <= 42) || i == 70) continue;
    CameraFrame f;
    f.image = cv::Mat1b(48, 64, static_cast<uint8_t>(i));
    f.sequence = i;
    f.sensor_time_ns = 5000000LL * i;
    f.pattern_index = i % 5;
    EXPECT_TRUE((*w)->WriteFrame(f));
  }
  EXPECT_TRUE((*w)->Close());
  return path;
}

TEST(InspectCli, ReportsCountsRateGapsAndRig) {
  const fs::path dir = ::articula::testing::TempDir("inspect_gaps");
  const std::string path = WriteSessionWithGaps(dir);
  const auto r = RunCli("inspect --json " + path, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const char* expected : {"\"complete\":true", "\"frames\":96", "\"frame_rate_hz\":200", "\"missing_frames\":4",
                               "\"gaps\":[{\"after\":39,\"missing\":3},{\"after\":69,\"missing\":1}]",
                               "\"rig_id\":\"rig-7\"", "\"codec\":\"ps3+2\"", "\"camera\":[640,480]",
                               "\"topic\":\"/camera/image\",\"schema\":\"foxglove.RawImage\",\"messages\":96"})
    EXPECT_NE(r.out.find(expected), std::string::npos) << "missing " << expected << " in " << r.out;
  // 99 frame intervals of 5 ms minus none: 495 ms.
  EXPECT_NE(r.out.find("\"duration_s\":0.495"), std::string::npos) << r.out;

  const auto text = RunCli("inspect " + path, dir);
  ASSERT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("96 frames at 200.0 Hz, sequence 0..99, 4 missing in 2 gaps"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("gap after sequence 39: 3 frames"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("baseline 250.0 mm"), std::string::npos) << text.out;
}

// A chunk stored twice (the hostile tester's file reported 103 frames of
// 100 with 0 missing, and more audio than the file lasts): what is really
// there is counted, and the duplicates are reported.
TEST(InspectCli, CountsAChunkStoredTwiceOnce) {
  const fs::path dir = ::articula::testing::TempDir("inspect_twice");
  const std::string path = (dir / "twice.mcap").string();
  {
    io::RigDescription rig;
    rig.rig_id = "rig-7";
    rig.calibration = sim::DefaultRigCalibration();
    rig.codec.name = "ps3+2";
    io::mcap::WriterOptions o = io::SessionWriterOptions();
    o.chunk_size = 16 * 1024;
    auto w = io::SessionWriter::Create(path, rig, o);
    ASSERT_TRUE(w) << w.message();
    for (int i = 0; i < 100; ++i) {
      CameraFrame f;
      f.image = cv::Mat1b(48, 64, static_cast<uint8_t>(i));
      f.sequence = i;
      f.sensor_time_ns = 5000000LL * i;
      f.pattern_index = i % 5;
      ASSERT_TRUE((*w)->WriteFrame(f));
      ASSERT_TRUE((*w)->WriteTrigger({static_cast<uint64_t>(i), f.sensor_time_ns, i % 5}));
      if (i % 10 == 0) {  // 80 samples of 16 kHz per frame: 0.5 s in all
        io::AudioBlock a;
        a.sample_rate_hz = 16000;
        a.channels = 1;
        a.first_sample = static_cast<uint64_t>(i) * 80;
        a.time_ns = f.sensor_time_ns;
        a.samples.assign(800, static_cast<int16_t>(i));
        ASSERT_TRUE((*w)->WriteAudio(a));
      }
    }
    ASSERT_TRUE((*w)->Close());
  }
  const auto before = RunCli("inspect --json " + path, dir);
  ASSERT_EQ(before.code, 0) << before.err;
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign((std::istreambuf_iterator<char>(in)), {});
  }
  size_t at = 8;  // the first chunk, stored again right after itself
  for (;;) {
    ASSERT_LT(at + 9, bytes.size());
    uint64_t len = 0;
    std::memcpy(&len, bytes.data() + at + 1, 8);
    if (static_cast<uint8_t>(bytes[at]) == io::mcap::kChunk) {
      bytes.insert(at + 9 + len, bytes.substr(at, 9 + len));
      break;
    }
    at += 9 + len;
  }
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  const auto r = RunCli("inspect --json " + path, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* expected : {"\"frames\":100,", "\"missing_frames\":0,", "\"triggers\":100,", "\"audio_samples\":8000,"})
    EXPECT_NE(r.out.find(expected), std::string::npos) << "missing " << expected << " in " << r.out;
  EXPECT_EQ(r.out.find("\"duplicate_frames\":0,"), std::string::npos) << r.out;
  EXPECT_NE(before.out.find("\"duplicate_frames\":0,"), std::string::npos) << before.out;
  const auto text = RunCli("inspect " + path, dir);
  EXPECT_NE(text.out.find("audio: 0.50 s at 16000 Hz"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("stored twice and counted once:"), std::string::npos) << text.out;
}

TEST(InspectCli, TruncatedSessionWarnsAndStillReports) {
  const fs::path dir = ::articula::testing::TempDir("inspect_cut");
  const std::string path = WriteSessionWithGaps(dir);
  fs::resize_file(path, fs::file_size(path) * 2 / 3);
  const auto r = RunCli("inspect " + path, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("warning:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("messages recovered"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("INCOMPLETE"), std::string::npos) << r.out;
}

TEST(InspectCli, BadInputExitsWithCode2) {
  const fs::path dir = ::articula::testing::TempDir("inspect_bad");
  std::ofstream(dir / "notes.txt") << "not a session at all";
  auto r = RunCli("inspect " + (dir / "notes.txt").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("not an MCAP file"), std::string::npos) << r.err;
  r = RunCli("inspect " + (dir / "absent.mcap").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("session file not found"), std::string::npos) << r.err;
  {
    auto w = io::mcap::Writer::Open((dir / "wrong.mcap").string(), io::mcap::WriterOptions());
    auto s = (*w)->AddSchema("my.Image", "protobuf", "");
    auto c = (*w)->AddChannel(*s, io::kImageTopic, "protobuf");
    ASSERT_TRUE((*w)->WriteMessage(*c, 0, 0, 0, ""));
    ASSERT_TRUE((*w)->Close());
  }
  r = RunCli("inspect " + (dir / "wrong.mcap").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("expected 'foxglove.RawImage'"), std::string::npos) << r.err;
  std::ofstream(dir / "short.mcap") << "\x89MC";
  r = RunCli("inspect " + (dir / "short.mcap").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("before its header"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace articula
