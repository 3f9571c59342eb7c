// Sessions: frames, triggers, audio and transcript through MCAP and back, the
// rig description, truncation, wrong schemas, and the official reader's view.
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "pipeline/io/session.h"
#include "tests/support/test_rig.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula::io {
namespace {

namespace fs = std::filesystem;

struct Collected final : SessionVisitor {
  std::vector<CameraFrame> frames;
  std::vector<TriggerEvent> triggers;
  std::vector<AudioBlock> audio;
  std::vector<TranscriptEntry> transcript;
  void OnFrame(const CameraFrame& f) override {
    CameraFrame copy = f;
    copy.image = f.image.clone();
    frames.push_back(copy);
  }
  void OnTrigger(const TriggerEvent& t) override { triggers.push_back(t); }
  void OnAudio(const AudioBlock& a) override { audio.push_back(a); }
  void OnTranscript(const TranscriptEntry& t) override { transcript.push_back(t); }
};

RigDescription Rig() { return ::articula::testing::DistortedPs32Rig("sim-test"); }

// 40 frames at 200 Hz (5 ms apart), sequence 100.., a trigger per frame,
// 16 kHz audio in 10 ms blocks, one transcript entry.
std::vector<CameraFrame> WriteSample(const std::string& path, size_t chunk_size = 1 << 20) {
  mcap::WriterOptions o = SessionWriterOptions();
  o.chunk_size = chunk_size;
  auto w = SessionWriter::Create(path, Rig(), o);
  EXPECT_TRUE(w) << w.message();
  EXPECT_TRUE((*w)->WriteTranscript({"the birch canoe slid on the smooth planks", 0, 200000000}));
  std::mt19937 rng(1);
  std::vector<CameraFrame> frames;
  for (int i = 0; i < 40; ++i) {
    CameraFrame f;
    f.image.create(480, 640);
    cv::randu(f.image, 0, 256);
    f.sequence = 100 + i;
    f.sensor_time_ns = 5000000LL * i;
    f.host_time_ns = 5000000LL * i + 120000;
    f.pattern_index = i % 5;
    EXPECT_TRUE((*w)->WriteTrigger({static_cast<uint64_t>(i), f.sensor_time_ns, i % 5}));
    EXPECT_TRUE((*w)->WriteFrame(f));
    if (i % 2 == 0) {
      AudioBlock a;
      a.sample_rate_hz = 16000;
      a.first_sample = static_cast<uint64_t>(i / 2) * 160;
      a.time_ns = f.sensor_time_ns;
      a.samples.resize(160);
      for (auto& s : a.samples) s = static_cast<int16_t>(rng() % 2000 - 1000);
      EXPECT_TRUE((*w)->WriteAudio(a));
    }
    frames.push_back(f);
  }
  EXPECT_TRUE((*w)->Close());
  return frames;
}

TEST(Session, RoundTrip) {
  const fs::path dir = ::articula::testing::TempDir("session_roundtrip");
  const std::string path = (dir / "s.mcap").string();
  const auto written = WriteSample(path);
  Collected got;
  auto info = ReadSession(path, &got);
  ASSERT_TRUE(info) << info.message();
  EXPECT_TRUE(info->file.complete);
  EXPECT_EQ(info->file.warning, "");
  ASSERT_EQ(got.frames.size(), 40u);
  for (size_t i = 0; i < written.size(); ++i) {
    EXPECT_EQ(got.frames[i].sequence, written[i].sequence);
    EXPECT_EQ(got.frames[i].sensor_time_ns, written[i].sensor_time_ns);
    EXPECT_EQ(got.frames[i].host_time_ns, written[i].host_time_ns);
    EXPECT_EQ(got.frames[i].pattern_index, written[i].pattern_index);
    EXPECT_EQ(cv::norm(got.frames[i].image, written[i].image, cv::NORM_INF), 0.0) << i;
  }
  EXPECT_EQ(got.triggers.size(), 40u);
  ASSERT_EQ(got.audio.size(), 20u);
  EXPECT_EQ(got.audio[3].first_sample, 480u);
  EXPECT_EQ(got.audio[3].samples.size(), 160u);
  ASSERT_EQ(got.transcript.size(), 1u);
  EXPECT_EQ(got.transcript[0].text, "the birch canoe slid on the smooth planks");
  ASSERT_TRUE(info->has_rig);
  EXPECT_EQ(info->rig.rig_id, "sim-test");
  EXPECT_EQ(info->rig.codec.name, "ps3+2");
  EXPECT_EQ(info->rig.calibration.camera_distortion, Rig().calibration.camera_distortion);
  EXPECT_LT(cv::norm(info->rig.calibration.proj_from_cam_rotation - Rig().calibration.proj_from_cam_rotation), 1e-12);
}

TEST(Session, TruncatedSessionKeepsTheFramesBeforeTheCut) {
  const fs::path dir = ::articula::testing::TempDir("session_cut");
  const std::string path = (dir / "s.mcap").string();
  const auto written = WriteSample(path, 200000);  // ~3 frames per chunk
  const auto size = fs::file_size(path);
  std::string bytes(size, '\0');
  std::ifstream(path, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(size));
  size_t previous = 0;
  for (int k = 1; k <= 20; ++k) {
    const size_t cut = size * k / 21;
    const std::string cut_path = (dir / "cut.mcap").string();
    std::ofstream(cut_path, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(cut));
    Collected got;
    auto info = ReadSession(cut_path, &got);
    ASSERT_TRUE(info) << info.message();
    EXPECT_NE(info->file.warning, "") << cut;
    EXPECT_GE(got.frames.size(), previous);
    previous = got.frames.size();
    for (size_t i = 0; i < got.frames.size(); ++i) ASSERT_EQ(got.frames[i].sequence, written[i].sequence);
  }
  EXPECT_GT(previous, 30u);
}

TEST(Session, NegativeTimesAreRefused) {
  const fs::path dir = ::articula::testing::TempDir("session_negative");
  auto w = SessionWriter::Create((dir / "s.mcap").string(), Rig());
  ASSERT_TRUE(w);
  const Status s = (*w)->WriteTrigger({0, -5, 0});
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("negative"), std::string::npos) << s.message();
}

TEST(Session, WrongSchemaIsRefused) {
  const fs::path dir = ::articula::testing::TempDir("session_schema");
  const std::string path = (dir / "s.mcap").string();
  {
    auto w = mcap::Writer::Open(path, mcap::WriterOptions());
    auto s = (*w)->AddSchema("sensor_msgs/Image", "ros1msg", "uint32 height");
    auto c = (*w)->AddChannel(*s, kImageTopic, "ros1");
    ASSERT_TRUE((*w)->WriteMessage(*c, 0, 0, 0, "xx"));
    ASSERT_TRUE((*w)->Close());
  }
  auto info = ReadSession(path, nullptr);
  ASSERT_FALSE(info);
  EXPECT_NE(info.message().find("channel /camera/image has schema 'sensor_msgs/Image'"), std::string::npos)
      << info.message();
  EXPECT_NE(info.message().find("expected 'foxglove.RawImage'"), std::string::npos) << info.message();
}

TEST(Session, SessionWithoutFramesReadsEmpty) {
  const fs::path dir = ::articula::testing::TempDir("session_empty");
  const std::string path = (dir / "s.mcap").string();
  {
    auto w = SessionWriter::Create(path, Rig());
    ASSERT_TRUE(w);
    ASSERT_TRUE((*w)->Close());
  }
  Collected got;
  auto info = ReadSession(path, &got);
  ASSERT_TRUE(info) << info.message();
  EXPECT_EQ(info->frames, 0u);
  EXPECT_TRUE(info->has_rig);
  EXPECT_EQ(info->channels.size(), 5u);
}

using ::articula::testing::RunCapture;

TEST(Session, OfficialReaderSeesSchemasChannelsAndDecodesMessages) {
  const fs::path interop = ARTICULA_INTEROP_DIR;
  if (!fs::is_directory(interop / "node_modules" / "@mcap" / "core") || RunCapture("command -v node").empty())
    GTEST_SKIP() << "@mcap/core not installed: run 'make test' or 'npm ci --prefix " << interop.string() << "'";
  const fs::path dir = ::articula::testing::TempDir("session_interop");
  const std::string path = (dir / "s.mcap").string();
  WriteSample(path, 300000);
  const std::string json = RunCapture("node " + (interop / "read_mcap.mjs").string() + " " + path + " 2>&1");
  for (const char* expected :
       {"\"name\":\"foxglove.RawImage\",\"encoding\":\"protobuf\"", "\"name\":\"articula.proto.FrameInfo\"",
        "\"/camera/image\":40", "\"/camera/frame_info\":40", "\"/projector/trigger\":40", "\"/audio\":20",
        "\"/transcript\":1", "\"statisticsMessages\":141", "\"streamMessages\":141", "\"streamDone\":true",
        "\"name\":\"calibration.yml\"", "\"name\":\"articula.rig\"",
        // Decoded with protobufjs from our FileDescriptorSets (defaults omitted):
        "\"width\":640,\"height\":480,\"encoding\":\"mono8\",\"step\":640,\"data\":\"bytes:307200\",\"frame_id\":\"camera\"",
        "\"sequence\":\"100\",\"host_time_ns\":\"120000\"", "\"sample_rate_hz\":16000", "\"/projector/trigger\":{}"})
    EXPECT_NE(json.find(expected), std::string::npos) << "missing " << expected << " in\n" << json.substr(0, 3000);
}

}  // namespace
}  // namespace articula::io
