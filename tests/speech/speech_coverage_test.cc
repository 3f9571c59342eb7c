// The loudness check of alignments (pipeline/speech/speech_coverage.h), on
// made-up audio whose loud and quiet stretches are known to the sample.
#include "pipeline/speech/speech_coverage.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace articula::speech {
namespace {

// 2 s at 16 kHz: noise at -60 dBFS, with 300 Hz bursts at -13 dBFS over
// [0.2, 0.6) and [1.0, 1.4) s.
std::vector<int16_t> Bursts(double noise_amplitude = 0.001) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, noise_amplitude * 32767);
  std::vector<int16_t> a(32000);
  for (size_t i = 0; i < a.size(); ++i) {
    const double t = static_cast<double>(i) / 16000;
    const bool loud = (t >= 0.2 && t < 0.6) || (t >= 1.0 && t < 1.4);
    a[i] = static_cast<int16_t>(std::lround(noise(rng) + (loud ? 0.3 * 32767 * std::sin(2 * M_PI * 300 * t) : 0)));
  }
  return a;
}

Alignment OneWord(double start, double end) {
  Alignment a;
  a.duration_s = 2;
  a.phones = {{"SIL", 0, start, -1}, {"AA", start, end, 0}, {"SIL", end, 2, -1}};
  a.words = {{"ah", start, end, 1, 1, "dictionary", -10, true}};
  return a;
}

TEST(SpeechCoverage, FrameLevels) {
  const auto levels = FrameLevelsDb(Bursts());
  ASSERT_EQ(levels.size(), 200u);  // one per 10 ms
  EXPECT_NEAR(levels[40], 20 * std::log10(0.3 / std::sqrt(2.0)), 0.3);  // a sine's RMS: amplitude / sqrt 2
  EXPECT_NEAR(levels[80], -60, 1.0);
}

TEST(SpeechCoverage, SpeechInASilenceIsFound) {
  const Coverage c = CheckCoverage(OneWord(0.2, 0.6), Bursts());
  ASSERT_TRUE(c.judged);
  ASSERT_EQ(c.speech_in_silence.size(), 1u);
  // The second burst; a 25 ms window ending inside it makes the first
  // frame before it loud too.
  EXPECT_NEAR(c.speech_in_silence[0].first, 1.0, 0.03);
  EXPECT_NEAR(c.speech_in_silence[0].second, 1.4, 0.03);
  EXPECT_TRUE(c.silent_words.empty());
}

TEST(SpeechCoverage, AWordOverSilenceWasNotSaid) {
  Alignment a = OneWord(0.2, 0.6);
  a.phones = {{"SIL", 0, 0.2, -1}, {"AA", 0.2, 0.6, 0}, {"SIL", 0.6, 1.0, -1}, {"OW", 1.0, 1.4, 1},
              {"SIL", 1.4, 1.6, -1}, {"IY", 1.6, 1.9, 2}, {"SIL", 1.9, 2.0, -1}};
  a.words = {{"ah", 0.2, 0.6, 1, 1, "dictionary", -10, true}, {"oh", 1.0, 1.4, 3, 1, "dictionary", -10, true},
             {"ee", 1.6, 1.9, 5, 1, "dictionary", -10, true}};
  const Coverage c = CheckCoverage(a, Bursts());
  EXPECT_TRUE(c.speech_in_silence.empty());
  EXPECT_EQ(c.silent_words, (std::vector<int>{2}));
}

TEST(SpeechCoverage, ShortLoudRunsAtABoundaryAreLetBe) {
  // The word ends 0.1 s early: 100 ms of the burst in the silence, under 150 ms.
  Alignment a = OneWord(0.2, 0.5);
  a.phones.push_back({"OW", 1.0, 1.4, 1});
  a.phones = {{"SIL", 0, 0.2, -1}, {"AA", 0.2, 0.5, 0}, {"SIL", 0.5, 1.0, -1}, {"OW", 1.0, 1.4, 1}, {"SIL", 1.4, 2, -1}};
  a.words.push_back({"oh", 1.0, 1.4, 3, 1, "dictionary", -10, true});
  EXPECT_TRUE(CheckCoverage(a, Bursts()).speech_in_silence.empty());
}

TEST(SpeechCoverage, TooNoisyToJudge) {
  // Noise at -13 dBFS: the bursts stand less than 15 dB above it.
  const Coverage c = CheckCoverage(OneWord(0.2, 0.6), Bursts(0.25));
  EXPECT_FALSE(c.judged);
  EXPECT_TRUE(c.speech_in_silence.empty());
}

}  // namespace
}  // namespace articula::speech
