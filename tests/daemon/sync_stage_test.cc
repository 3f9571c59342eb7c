// SyncStage: complete groups go on as pool slots in pattern order; broken
// groups, mid-cycle starts and groups decode has no room for are dropped
// whole and counted; every slot comes back to the pool (no leak).
#include "daemon/sync_stage.h"

#include <vector>

#include <gtest/gtest.h>

namespace articula::daemon {
namespace {

struct Rig {
  FramePool pool{64, cv::Size(8, 8)};
  SpscRing<int> in{64};
  SpscRing<SlotGroup> out;
  SpscRing<SlotGroup> done{16};
  SyncStage sync;
  explicit Rig(size_t out_capacity = 16) : out(out_capacity), sync(5, &pool, &in, &out, &done) {}
  // A frame as ingest would hand it on.
  void Frame(uint64_t sequence, int pattern) {
    const int slot = pool.TryAcquire();
    ASSERT_GE(slot, 0);
    pool.frame(slot).sequence = sequence;
    pool.frame(slot).pattern_index = pattern;
    pool.frame(slot).host_time_ns = static_cast<int64_t>(sequence) * 5'000'000;
    ASSERT_TRUE(in.TryPush(slot));
  }
  void Cycle(uint64_t first) {
    for (int j = 0; j < 5; ++j) Frame(first + j, j);
  }
  // What decode would do: take every group, check it, hand it back.
  std::vector<uint64_t> Decode() {
    std::vector<uint64_t> firsts;
    SlotGroup g;
    while (out.TryPop(&g)) {
      EXPECT_EQ(g.count, 5);
      for (int j = 0; j < g.count; ++j) {  // never a mixed group
        const CameraFrame& f = pool.frame(g.slots[j]);
        EXPECT_EQ(f.pattern_index, j);
        EXPECT_EQ(f.sequence, g.id.first_sequence + j);
      }
      EXPECT_EQ(g.last_host_time_ns, static_cast<int64_t>(g.id.first_sequence + 4) * 5'000'000);
      firsts.push_back(g.id.first_sequence);
      EXPECT_TRUE(done.TryPush(g));
    }
    return firsts;
  }
};

TEST(SyncStage, CompleteGroupsPassInOrder) {
  Rig rig;
  for (uint64_t g = 0; g < 3; ++g) rig.Cycle(5 * g);
  while (rig.sync.Step()) {
  }
  EXPECT_EQ(rig.Decode(), (std::vector<uint64_t>{0, 5, 10}));
  rig.sync.Step();  // frees what decode handed back
  EXPECT_EQ(rig.pool.free_slots(), 64);
  EXPECT_EQ(rig.sync.counters().groups.load(), 3u);
  EXPECT_EQ(rig.sync.counters().frames_dropped.load(), 0u);
}

// A start mid-cycle, then a lost frame (sequence 16): only whole groups pass,
// sync is regained at the next pattern 0, and no slot is lost.
TEST(SyncStage, FaultsDropWholeGroupsAndResync) {
  Rig rig;
  rig.Frame(3, 3);
  rig.Frame(4, 4);
  rig.Cycle(5);
  rig.Frame(10, 0);
  rig.Frame(11, 1);
  rig.Frame(12, 2);
  rig.Frame(13, 3);
  rig.Frame(14, 4);
  rig.Frame(15, 0);
  rig.Frame(17, 2);  // 16 lost
  rig.Frame(18, 3);
  rig.Frame(19, 4);
  rig.Cycle(20);
  rig.Frame(25, 0);  // the stream ends mid-group
  rig.Frame(26, 1);
  while (rig.sync.Step()) {
  }
  EXPECT_EQ(rig.Decode(), (std::vector<uint64_t>{5, 10, 20}));
  rig.sync.Finish();
  const SyncCounters& c = rig.sync.counters();
  EXPECT_EQ(c.groups.load(), 3u);
  EXPECT_EQ(c.groups_broken.load(), 2u);   // 15 (by the loss), 25-26 (at the end)
  EXPECT_EQ(c.frames_dropped.load(), 8u);  // 3, 4, 15, 17, 18, 19, 25, 26
  EXPECT_EQ(c.sequence_gaps.load(), 1u);
  EXPECT_EQ(rig.pool.free_slots(), 64);
}

// Decode is behind: its ring (2 groups) fills; later complete groups are
// dropped whole, counted, and their slots freed at once.
TEST(SyncStage, GroupsDecodeHasNoRoomForAreDroppedWhole) {
  Rig rig(2);
  for (uint64_t g = 0; g < 5; ++g) rig.Cycle(5 * g);
  while (rig.sync.Step()) {
  }
  const SyncCounters& c = rig.sync.counters();
  EXPECT_EQ(c.groups.load(), 2u);
  EXPECT_EQ(c.groups_dropped_behind.load(), 3u);
  EXPECT_EQ(rig.pool.free_slots(), 64 - 10);  // only the two waiting groups hold slots
  EXPECT_EQ(rig.Decode(), (std::vector<uint64_t>{0, 5}));
  rig.sync.Finish();
  EXPECT_EQ(rig.pool.free_slots(), 64);
}

TEST(SyncStage, RejectsAPatternCountItCannotHold) {
  FramePool pool(4, cv::Size(8, 8));
  SpscRing<int> in(4);
  SpscRing<SlotGroup> out(4), done(4);
  EXPECT_THROW(SyncStage(0, &pool, &in, &out, &done), std::invalid_argument);
  EXPECT_THROW(SyncStage(kMaxPatterns + 1, &pool, &in, &out, &done), std::invalid_argument);
}

}  // namespace
}  // namespace articula::daemon

namespace articula::daemon {
namespace {

// Trigger sync after a stall of the process thread: ingest filled sync's
// ring with 60 frames and then dropped the frames that found no room, but
// their triggers went on into the trigger ring: 256 triggers from the first
// waiting frame's on. The stage hands the assigner only the triggers each
// frame may need, so its 64-trigger history still holds them: all 12
// groups complete, none mixed. (Handing it all 256 at once would leave it
// the last 64, none of these frames'.)
TEST(SyncStage, ABacklogOfTriggersAfterAStallLosesNothing) {
  FramePool pool(64, cv::Size(8, 8));
  SpscRing<int> in(64);
  SpscRing<SlotGroup> out(16), done(32);
  SpscRing<TriggerEvent> triggers(512);
  sync::GroupSyncOptions o;
  o.patterns.mode = sync::PatternAssignerOptions::Mode::kTrigger;
  SyncStage stage(o, &pool, &in, &out, &done, /*lossless=*/true, &triggers);
  for (uint64_t s = 240; s < 240 + 256; ++s)
    ASSERT_TRUE(triggers.TryPush({s, static_cast<int64_t>(s) * 5'000'000, static_cast<int>(s % 5)}));
  for (uint64_t s = 240; s < 300; ++s) {
    const int slot = pool.TryAcquire();
    CameraFrame& f = pool.frame(slot);
    f.sequence = s;
    f.sensor_time_ns = static_cast<int64_t>(s) * 5'000'000;
    f.pattern_index = -7;  // not trusted: the pattern must come from the triggers
    ASSERT_TRUE(in.TryPush(slot));
  }
  std::vector<uint64_t> firsts;
  for (int k = 0; k < 200; ++k) {
    if (!stage.Step() && !stage.Flush() && in.size() == 0) break;
    SlotGroup g;
    while (out.TryPop(&g)) {
      for (int j = 0; j < g.count; ++j) EXPECT_EQ(pool.frame(g.slots[j]).sequence, g.id.first_sequence + j);
      firsts.push_back(g.id.first_sequence);
      EXPECT_TRUE(done.TryPush(g));
    }
  }
  EXPECT_EQ(firsts.size(), 12u);
  EXPECT_EQ(firsts.front(), 240u);
  EXPECT_EQ(stage.counters().frames_without_pattern.load(), 0u);
}

}  // namespace
}  // namespace articula::daemon
