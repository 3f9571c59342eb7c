// Audio in for alignment: WAV, FLAC and OGG through libsndfile
// (io::ReadAudio), then to 16 kHz mono (speech::ToMono).
#include <sndfile.h>

#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/io/wav_io.h"
#include "pipeline/speech/resample.h"

namespace articula::speech {
namespace {

// 1 s of a 300 Hz tone at 22.05 kHz, stereo.
io::Audio Tone() {
  io::Audio a;
  a.sample_rate_hz = 22050;
  a.channels = 2;
  for (int i = 0; i < 22050; ++i) {
    const auto v = static_cast<int16_t>(std::lround(12000 * std::sin(2 * M_PI * 300 * i / 22050.0)));
    a.samples.push_back(v);
    a.samples.push_back(v);
  }
  return a;
}

void WriteWith(const io::Audio& a, const std::string& path, int format) {
  SF_INFO info{};
  info.samplerate = a.sample_rate_hz;
  info.channels = a.channels;
  info.format = format;
  SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
  ASSERT_NE(f, nullptr) << sf_strerror(nullptr);
  sf_writef_short(f, a.samples.data(), static_cast<sf_count_t>(a.samples.size() / 2));
  sf_close(f);
}

// Zero crossings of the 16 kHz mono signal: 600 for 1 s of 300 Hz.
int Crossings(const std::vector<int16_t>& s) {
  int n = 0;
  for (size_t i = 1; i < s.size(); ++i) n += (s[i - 1] < 0) != (s[i] < 0);
  return n;
}

TEST(AudioInput, WavFlacAndOggReadTheSame) {
  const io::Audio tone = Tone();
  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(io::WriteWav(tone, dir + "/tone.wav").ok());
  WriteWith(tone, dir + "/tone.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_16);
  WriteWith(tone, dir + "/tone.ogg", SF_FORMAT_OGG | SF_FORMAT_VORBIS);
  for (const char* name : {"tone.wav", "tone.flac", "tone.ogg"}) {
    auto a = io::ReadAudio(dir + "/" + name);
    ASSERT_TRUE(a) << name << ": " << a.message();
    EXPECT_EQ(a->sample_rate_hz, 22050) << name;
    EXPECT_EQ(a->channels, 2) << name;
    EXPECT_NEAR(a->duration_s(), 1.0, 0.001) << name;
    if (std::string(name) != "tone.ogg") {
      EXPECT_EQ(a->samples, tone.samples) << name;  // lossless
    }
    auto mono = ToMono(*a);
    ASSERT_TRUE(mono) << mono.message();
    EXPECT_NEAR(static_cast<double>(mono->size()), 16000, 2) << name;
    EXPECT_NEAR(Crossings(*mono), 600, 4) << name;  // Vorbis keeps the pitch
  }
}

TEST(AudioInput, NotAudioIsNamed) {
  const std::string path = ::testing::TempDir() + "/not_audio.wav";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("this is text", f);
  std::fclose(f);
  auto a = io::ReadAudio(path);
  ASSERT_FALSE(a);
  EXPECT_NE(a.message().find(path), std::string::npos);
  EXPECT_NE(a.message().find("not a readable audio file"), std::string::npos) << a.message();
}

}  // namespace
}  // namespace articula::speech
