// A session's speech for `articula align` (pipeline/reconstruct/session_speech.h):
// the audio channel as one track on the session clock, the transcript, the
// 3D frames' spans; bad audio blocks named.
#include "pipeline/reconstruct/session_speech.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "tests/support/test_rig.h"

namespace articula::reconstruct {
namespace {

io::RigDescription Rig() { return ::articula::testing::DistortedPs32Rig("speech-test"); }

// 15 camera frames (3 groups of 5) from 2 s on the session clock; audio
// blocks of 0.1 s whose stream counter starts at 32,000 (the recording
// began 2 s into the stream), with block 3 missing.
std::string WriteSession(const std::string& name, int bad_rate_block = -1) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  auto w = io::SessionWriter::Create(path, Rig());
  EXPECT_TRUE(w) << w.message();
  EXPECT_TRUE((*w)->WriteTranscript({"front center", 2'100'000'000, 2'400'000'000}));
  for (int i = 0; i < 15; ++i) {
    CameraFrame f;
    f.image = cv::Mat1b(480, 640, uint8_t{0});
    f.sequence = 700 + static_cast<uint64_t>(i);
    f.sensor_time_ns = 2'000'000'000LL + 5'000'000LL * i;
    f.host_time_ns = f.sensor_time_ns + 1'500'000;
    f.pattern_index = i % 5;
    EXPECT_TRUE((*w)->WriteFrame(f));
  }
  for (int b = 0; b < 6; ++b) {
    if (b == 3) continue;
    io::AudioBlock a;
    a.sample_rate_hz = b == bad_rate_block ? 0 : 16000;
    a.first_sample = 32000 + static_cast<uint64_t>(b) * 1600;
    a.time_ns = 2'000'000'000LL + 100'000'000LL * b;
    a.samples.assign(1600, static_cast<int16_t>(100 * (b + 1)));
    EXPECT_TRUE((*w)->WriteAudio(a));
  }
  EXPECT_TRUE((*w)->Close());
  return path;
}

TEST(SessionSpeech, TheTrackStartsAtItsFirstBlock) {
  const std::string path = WriteSession("articula_session_speech.mcap");
  auto s = ReadSessionSpeech(path);
  ASSERT_TRUE(s) << s.message();
  // Sample 0 of the track is the first block's first sample, at 2 s.
  EXPECT_EQ(s->origin_ns, 2'000'000'000LL);
  EXPECT_EQ(s->audio.sample_rate_hz, 16000);
  ASSERT_EQ(s->audio.samples.size(), 6u * 1600);
  EXPECT_EQ(s->audio.samples[0], 100);
  EXPECT_EQ(s->audio.samples[3 * 1600], 0);  // the missing block is silence, and counted
  EXPECT_EQ(s->audio.samples[4 * 1600], 500);
  EXPECT_EQ(s->audio_gap_samples, 1600u);
  ASSERT_EQ(s->transcript.size(), 1u);
  EXPECT_EQ(s->pattern_count, 5);
  ASSERT_EQ(s->frames.size(), 3u);
  EXPECT_EQ(s->frames[1].index, 1u);
  EXPECT_EQ(s->frames[1].first_ns, 2'025'000'000LL);
  EXPECT_EQ(s->frames[1].last_ns, 2'045'000'000LL);
  std::filesystem::remove(path);
}

TEST(SessionSpeech, ABadAudioBlockIsNamed) {
  const std::string path = WriteSession("articula_session_speech_bad.mcap", 2);
  auto s = ReadSessionSpeech(path);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("audio block at sample 35200"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("expected a positive rate"), std::string::npos) << s.message();
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace articula::reconstruct
