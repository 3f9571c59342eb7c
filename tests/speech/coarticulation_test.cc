// The coarticulation model moves the mouth like speech: lips shut on p b m,
// open vowels open the jaw, rounded vowels round the lips, and nothing jumps.
#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/speech/coarticulation.h"

namespace articula::speech {
namespace {

// "pau b aa m uw p iy pau" at a brisk 80 ms per phone (about 12 phones/s).
std::vector<Phone> Timeline() {
  std::vector<Phone> phones;
  double t = 0;
  for (const char* p : {"pau", "b", "aa", "m", "uw", "p", "iy", "pau"}) {
    phones.push_back({p, t, t + 0.08});
    t += 0.08;
  }
  return phones;
}

TEST(Coarticulation, LipsCloseOnBilabials) {
  const Coarticulation c(Timeline(), CoarticulationOptions());
  for (const Phone& p : c.phones())
    if (p.name == "b" || p.name == "m" || p.name == "p") {
      const Articulation a = c.At(p.centre_s());
      // Closed: under half a millimetre, less than the skin's own roughness.
      EXPECT_LT(a.LipApertureMm(), 0.5) << p.name << " at " << p.centre_s();
      EXPECT_GT(a.lip_closure, 0.95) << p.name;
    }
}

TEST(Coarticulation, VowelsShapeJawAndLips) {
  const Coarticulation c(Timeline(), CoarticulationOptions());
  const auto& ph = c.phones();
  const Articulation aa = c.At(ph[2].centre_s()), uw = c.At(ph[4].centre_s()), iy = c.At(ph[6].centre_s());
  // /aa/ between two bilabials still opens wide (target 18 mm).
  EXPECT_GT(aa.jaw_open_mm, 12.0);
  EXPECT_LT(aa.jaw_open_mm, 20.0);
  EXPECT_GT(aa.LipApertureMm(), 8.0);
  EXPECT_GT(uw.lip_round, 0.8);
  EXPECT_GT(iy.lip_spread, 0.7);
  EXPECT_LT(iy.jaw_open_mm, aa.jaw_open_mm);
}

TEST(Coarticulation, MotionIsContinuousAndWithinHumanSpeed) {
  // Sampled at the camera's 200 Hz: the jaw moves at most ~250 mm/s in fast
  // speech (1.25 mm per 5 ms frame), the lip aperture a little faster.
  const Coarticulation c(Timeline(), CoarticulationOptions());
  Articulation prev = c.At(0);
  double max_jaw = 0, max_lips = 0;
  for (double t = 0.005; t < c.duration_s(); t += 0.005) {
    const Articulation a = c.At(t);
    max_jaw = std::max(max_jaw, std::abs(a.jaw_open_mm - prev.jaw_open_mm));
    max_lips = std::max(max_lips, std::abs(a.LipApertureMm() - prev.LipApertureMm()));
    prev = a;
  }
  EXPECT_LT(max_jaw, 1.25);
  EXPECT_LT(max_lips, 2.5);
  EXPECT_GT(max_jaw, 0.1);  // it does move
}

}  // namespace
}  // namespace articula::speech
