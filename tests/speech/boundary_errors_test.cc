// Comparing an alignment's boundaries with a reference timeline
// (pipeline/speech/boundary_errors.h), on hand-made timelines.
#include "pipeline/speech/boundary_errors.h"

#include <gtest/gtest.h>

namespace articula::speech {
namespace {

Alignment Aligned(std::vector<AlignedPhone> phones) {
  Alignment a;
  a.phones = std::move(phones);
  a.duration_s = a.phones.back().end_s;
  return a;
}

TEST(BoundaryErrors, MatchesByOverlapAcrossPronunciations) {
  // Festival says "ax" where the aligner chose IH; two pauses in a row are one.
  const std::vector<Phone> festival = {{"pau", 0, 0.2},  {"dh", 0.2, 0.25}, {"ax", 0.25, 0.3},
                                       {"b", 0.3, 0.4},  {"pau", 0.4, 0.5}, {"pau", 0.5, 0.6}};
  const Alignment a = Aligned({{"SIL", 0, 0.21, -1}, {"DH", 0.21, 0.25, 0}, {"IH", 0.25, 0.31, 0},
                               {"B", 0.31, 0.4, 1}, {"SIL", 0.4, 0.6, -1}});
  const BoundaryErrors e = CompareBoundaries(festival, a);
  EXPECT_EQ(e.reference_boundaries, 4);  // pau|dh dh|ax ax|b b|pau
  ASSERT_EQ(e.errors_s.size(), 4u);
  EXPECT_NEAR(e.errors_s[0], 0.01, 1e-9);
  EXPECT_NEAR(e.errors_s[1], 0.0, 1e-9);
  EXPECT_NEAR(e.errors_s[2], 0.01, 1e-9);
  EXPECT_NEAR(e.errors_s[3], 0.0, 1e-9);
  const BoundarySummary s = Summarize(e);
  EXPECT_EQ(s.found, 4);
  EXPECT_NEAR(s.median_abs_ms, 5, 1e-6);  // 0, 0, 10, 10
  EXPECT_NEAR(s.mean_ms, 5, 1e-6);
  EXPECT_DOUBLE_EQ(s.within_20ms, 1.0);
}

TEST(BoundaryErrors, APhoneWithoutACounterpartMissesItsBoundaries) {
  // The aligner has no phone for "t": the boundaries on both sides of it
  // are missed, and count as outside 30 ms.
  const std::vector<Phone> festival = {{"s", 0, 0.1}, {"t", 0.1, 0.15}, {"aa", 0.15, 0.3}, {"p", 0.3, 0.4}};
  const Alignment a = Aligned({{"S", 0, 0.13, 0}, {"AA", 0.13, 0.3, 0}, {"P", 0.3, 0.45, 0}});
  const BoundaryErrors e = CompareBoundaries(festival, a);
  EXPECT_EQ(e.reference_boundaries, 3);
  // "t" overlaps S (30 ms) more than AA (20 ms): s and t both match S, so
  // s|t is missed; t|aa is S|AA, 20 ms early; aa|p is exact.
  ASSERT_EQ(e.errors_s.size(), 2u);
  EXPECT_NEAR(e.errors_s[0], -0.02, 1e-9);
  EXPECT_NEAR(e.errors_s[1], 0.0, 1e-9);
  EXPECT_EQ(e.missed(), 1);
  const BoundarySummary s = Summarize(e);
  EXPECT_NEAR(s.within_30ms, 2.0 / 3, 1e-9);
  EXPECT_NEAR(s.within_20ms, 2.0 / 3, 1e-9);
  EXPECT_NEAR(s.median_abs_ms, 10, 1e-6);
}

}  // namespace
}  // namespace articula::speech
