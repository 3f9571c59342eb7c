// GroupTracker: the grouping decisions on identities alone (the same rules
// GroupAssembler's tests check with frames).
#include "pipeline/sync/group_tracker.h"

#include <gtest/gtest.h>

namespace articula::sync {
namespace {

using Step = GroupTracker::Step;

TEST(GroupTracker, CompletesAGroupOnItsLastPattern) {
  GroupTracker t(5);
  EXPECT_EQ(t.Push(10, 0).step, Step::kStarted);
  for (int j = 1; j < 4; ++j) EXPECT_EQ(t.Push(10 + j, j).step, Step::kExtended);
  EXPECT_EQ(t.Push(14, 4).step, Step::kCompleted);
  EXPECT_EQ(t.partial(), 0);
  EXPECT_EQ(t.stats().groups, 1u);
}

// Start in the middle of a cycle: frames before the next pattern 0 are
// dropped one by one, nothing is discarded, the next cycle is whole.
TEST(GroupTracker, AStartMidCycleDropsUntilPatternZero) {
  GroupTracker t(5);
  EXPECT_EQ(t.Push(3, 3).step, Step::kDropped);
  EXPECT_EQ(t.Push(4, 4).step, Step::kDropped);
  EXPECT_EQ(t.Push(5, 0).step, Step::kStarted);
  for (int j = 1; j < 5; ++j) t.Push(5 + j, j);
  EXPECT_EQ(t.stats().groups, 1u);
  EXPECT_EQ(t.stats().frames_dropped, 2u);
  EXPECT_EQ(t.stats().groups_dropped, 0u);
}

// A camera frame lost (sequence 12 missing): the group being formed is
// discarded at the next frame (2 frames), that frame too (pattern 3 starts
// nothing), and sync is regained at the next pattern 0.
TEST(GroupTracker, ALostFrameDiscardsItsGroupAndResyncs) {
  GroupTracker t(5);
  t.Push(10, 0);
  t.Push(11, 1);
  const GroupTracker::Result r = t.Push(13, 3);
  EXPECT_EQ(r.step, Step::kDropped);
  EXPECT_EQ(r.discarded, 2);
  EXPECT_EQ(t.Push(14, 4).step, Step::kDropped);
  EXPECT_EQ(t.Push(15, 0).step, Step::kStarted);
  EXPECT_EQ(t.stats().sequence_gaps, 1u);
  EXPECT_EQ(t.stats().groups_dropped, 1u);
  EXPECT_EQ(t.stats().frames_dropped, 4u);  // 10, 11, 13, 14
}

// A duplicated trigger shifts the pattern indices: the frame repeats pattern
// 1, so the group breaks; a new pattern 0 right after starts a new one.
TEST(GroupTracker, ARepeatedPatternBreaksTheGroup) {
  GroupTracker t(5);
  t.Push(0, 0);
  t.Push(1, 1);
  const GroupTracker::Result r = t.Push(2, 1);
  EXPECT_EQ(r.discarded, 2);
  EXPECT_EQ(r.step, Step::kDropped);
  const GroupTracker::Result s = t.Push(3, 0);
  EXPECT_EQ(s.discarded, 0);
  EXPECT_EQ(s.step, Step::kStarted);
}

TEST(GroupTracker, FinishDiscardsThePartialGroup) {
  GroupTracker t(5);
  t.Push(0, 0);
  t.Push(1, 1);
  t.Push(2, 2);
  EXPECT_EQ(t.Finish(), 3);
  EXPECT_EQ(t.stats().groups_dropped, 1u);
  EXPECT_EQ(t.Finish(), 0);
}

TEST(GroupTracker, OnePatternGroupsCompleteAtOnce) {
  GroupTracker t(1);
  EXPECT_EQ(t.Push(0, 0).step, Step::kCompleted);
  EXPECT_EQ(t.Push(1, 0).step, Step::kCompleted);
  EXPECT_EQ(t.stats().groups, 2u);
}

}  // namespace
}  // namespace articula::sync
