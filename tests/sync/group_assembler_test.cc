// Pattern groups from a frame stream with drops and desyncs: whole groups or nothing.
#include <gtest/gtest.h>

#include "pipeline/sync/group_assembler.h"

namespace articula::sync {
namespace {

CameraFrame Frame(uint64_t seq, int pattern) {
  CameraFrame f;
  f.image = cv::Mat1b(2, 2, static_cast<uint8_t>(seq));
  f.sequence = seq;
  f.sensor_time_ns = static_cast<int64_t>(seq) * 5000000;
  f.pattern_index = pattern;
  return f;
}

TEST(GroupAssembler, CleanStreamGivesEveryGroup) {
  GroupAssembler a({5});
  int groups = 0;
  for (uint64_t s = 0; s < 50; ++s)
    if (auto g = a.Push(Frame(s, s % 5))) {
      EXPECT_EQ(g->first_sequence, 5u * groups);
      EXPECT_EQ(g->frames.size(), 5u);
      EXPECT_EQ(g->frames[4].image(0, 0), static_cast<uint8_t>(5 * groups + 4));
      ++groups;
    }
  a.Finish();
  EXPECT_EQ(groups, 10);
  EXPECT_EQ(a.stats().groups_dropped, 0u);
  EXPECT_EQ(a.stats().frames_dropped, 0u);
}

TEST(GroupAssembler, DroppedFrameDropsItsWholeGroup) {
  GroupAssembler a({5});
  std::vector<uint64_t> starts;
  for (uint64_t s = 0; s < 30; ++s) {
    if (s == 12) continue;  // lost in transfer: group 10..14 is broken
    if (auto g = a.Push(Frame(s, s % 5))) starts.push_back(g->first_sequence);
  }
  a.Finish();
  EXPECT_EQ(starts, (std::vector<uint64_t>{0, 5, 15, 20, 25}));
  EXPECT_EQ(a.stats().groups_dropped, 1u);
  EXPECT_EQ(a.stats().frames_dropped, 4u);  // 10, 11 before the gap; 13, 14 after it
  EXPECT_EQ(a.stats().sequence_gaps, 1u);
}

TEST(GroupAssembler, DesynchronisedPatternIndexBreaksTheGroup) {
  GroupAssembler a({5});
  int groups = 0;
  for (uint64_t s = 0; s < 20; ++s) {
    int pattern = s % 5;
    if (s == 7) pattern = 3;  // projector skipped a pattern
    if (a.Push(Frame(s, pattern))) ++groups;
  }
  a.Finish();
  EXPECT_EQ(groups, 3);
  EXPECT_EQ(a.stats().groups_dropped, 1u);
  EXPECT_EQ(a.stats().frames_dropped, 2u + 3u);  // 5, 6 (partial) then 7, 8, 9 (no pattern 0)
}

TEST(GroupAssembler, PartialGroupAtTheEndIsCounted) {
  GroupAssembler a({5});
  for (uint64_t s = 0; s < 13; ++s) a.Push(Frame(s, s % 5));
  a.Finish();
  EXPECT_EQ(a.stats().groups, 2u);
  EXPECT_EQ(a.stats().groups_dropped, 1u);
  EXPECT_EQ(a.stats().frames_dropped, 3u);
}

}  // namespace
}  // namespace articula::sync
