// Real Festival: text to audio and phone timings, and the mouth following them.
#include <cstdlib>

#include <gtest/gtest.h>

#include "pipeline/speech/festival.h"
#include "pipeline/speech/coarticulation.h"

namespace articula::speech {
namespace {

TEST(Festival, SpeaksAHarvardSentenceWithPhoneTimings) {
  if (std::system("command -v festival >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "festival not installed (deploy/install-deps.sh installs festival festvox-kallpc16k)";
  auto u = Synthesize("The birch canoe slid on the smooth planks.");
  ASSERT_TRUE(u) << u.message();
  EXPECT_EQ(u->audio.sample_rate_hz, 16000);
  EXPECT_EQ(u->audio.channels, 1);
  ASSERT_GT(u->phones.size(), 20u);
  // The segments cover the audio: the last phone ends within 50 ms of its end.
  EXPECT_NEAR(u->phones.back().end_s, u->audio.duration_s(), 0.05);
  EXPECT_GT(u->audio.duration_s(), 1.5);
  EXPECT_LT(u->audio.duration_s(), 4.0);
  int bilabials = 0;
  const speech::Coarticulation c(u->phones, speech::CoarticulationOptions());
  for (const auto& p : u->phones)
    if (p.name == "b" || p.name == "m" || p.name == "p") {
      ++bilabials;
      EXPECT_LT(c.At(p.centre_s()).LipApertureMm(), 0.5) << p.name << " at " << p.centre_s() << " s";
    }
  EXPECT_EQ(bilabials, 3);  // birch, smooth, planks
}

TEST(Festival, EmptyTextIsAnError) {
  auto u = Synthesize("   ");
  ASSERT_FALSE(u);
  EXPECT_NE(u.message().find("empty text"), std::string::npos);
}

}  // namespace
}  // namespace articula::speech
