// Pattern groups from a frame stream with drops and desyncs: whole groups or
// nothing, numbered from the stream's origin; and with triggers only, the
// same groups whatever the frames' tags say.
#include <gtest/gtest.h>

#include "pipeline/sync/group_assembler.h"

namespace articula::sync {
namespace {

constexpr int64_t kPeriod = 5'000'000;

CameraFrame Frame(uint64_t seq, int pattern) {
  CameraFrame f;
  f.image = cv::Mat1b(2, 2, static_cast<uint8_t>(seq));
  f.sequence = seq;
  f.sensor_time_ns = static_cast<int64_t>(seq) * kPeriod;
  f.pattern_index = pattern;
  return f;
}

// Copies of the groups delivered (the assembler reuses its frames' buffers).
struct Collected {
  std::vector<FrameIdentity> ids;
  std::vector<std::vector<uint8_t>> first_pixels;
  GroupAssembler::GroupSink sink() {
    return [this](PatternGroup& g) {
      ids.push_back(g.id);
      std::vector<uint8_t> px;
      for (const CameraFrame& f : g.frames) px.push_back(f.image(0, 0));
      first_pixels.push_back(px);
    };
  }
  std::vector<uint64_t> starts() const {
    std::vector<uint64_t> s;
    for (const auto& id : ids) s.push_back(id.first_sequence);
    return s;
  }
};

TEST(GroupAssembler, CleanStreamGivesEveryGroup) {
  GroupAssembler a(5);
  Collected c;
  for (uint64_t s = 0; s < 50; ++s) a.Push(Frame(s, s % 5), c.sink());
  a.Finish(c.sink());
  ASSERT_EQ(c.ids.size(), 10u);
  for (size_t g = 0; g < 10; ++g) {
    EXPECT_EQ(c.ids[g].first_sequence, 5u * g);
    EXPECT_EQ(c.ids[g].index, g);
    EXPECT_EQ(c.ids[g].sensor_time_ns, static_cast<int64_t>(5 * g) * kPeriod);
    ASSERT_EQ(c.first_pixels[g].size(), 5u);
    EXPECT_EQ(c.first_pixels[g][4], static_cast<uint8_t>(5 * g + 4));
  }
  EXPECT_EQ(a.stats().groups_dropped, 0u);
  EXPECT_EQ(a.stats().frames_dropped, 0u);
}

TEST(GroupAssembler, DroppedFrameDropsItsWholeGroup) {
  GroupAssembler a(5);
  Collected c;
  for (uint64_t s = 0; s < 30; ++s) {
    if (s == 12) continue;  // lost in transfer: group 10..14 is broken
    a.Push(Frame(s, s % 5), c.sink());
  }
  a.Finish(c.sink());
  EXPECT_EQ(c.starts(), (std::vector<uint64_t>{0, 5, 15, 20, 25}));
  EXPECT_EQ(c.ids[2].index, 3u);  // the lost group keeps its number
  EXPECT_EQ(a.stats().groups_dropped, 1u);
  EXPECT_EQ(a.stats().frames_dropped, 4u);  // 10, 11 before the gap; 13, 14 after it
  EXPECT_EQ(a.stats().sequence_gaps, 1u);
}

TEST(GroupAssembler, DesynchronisedPatternIndexBreaksTheGroup) {
  GroupAssembler a(5);
  Collected c;
  for (uint64_t s = 0; s < 20; ++s) {
    int pattern = s % 5;
    if (s == 7) pattern = 3;  // projector skipped a pattern
    a.Push(Frame(s, pattern), c.sink());
  }
  a.Finish(c.sink());
  EXPECT_EQ(c.ids.size(), 3u);
  EXPECT_EQ(a.stats().groups_dropped, 1u);
  EXPECT_EQ(a.stats().frames_dropped, 2u + 3u);  // 5, 6 (partial) then 7, 8, 9 (no pattern 0)
}

TEST(GroupAssembler, PartialGroupAtTheEndIsCounted) {
  GroupAssembler a(5);
  Collected c;
  for (uint64_t s = 0; s < 13; ++s) a.Push(Frame(s, s % 5), c.sink());
  a.Finish(c.sink());
  EXPECT_EQ(a.stats().groups, 2u);
  EXPECT_EQ(a.stats().groups_dropped, 1u);
  EXPECT_EQ(a.stats().frames_dropped, 3u);
}

TEST(GroupAssembler, NumbersFromTheStreamsOriginNotTheFirstFrameSeen) {
  // A stretch of a stream whose frame 0 was sequence 100, seen from 117
  // (mid-cycle) to 134: 117..119 belong to no group; 120 starts 3D frame 4.
  GroupSyncOptions o;
  o.patterns.pattern_count = 5;
  o.sequence_origin = 100;
  GroupAssembler a(o);
  Collected c;
  for (uint64_t s = 117; s < 135; ++s) a.Push(Frame(s, s % 5), c.sink());
  a.Finish(c.sink());
  EXPECT_EQ(c.starts(), (std::vector<uint64_t>{120, 125, 130}));
  ASSERT_EQ(c.ids.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(c.ids[k].index, 4 + k);
  EXPECT_EQ(a.stats().frames_dropped, 3u);
}

// Trigger sync in arrival order: the next frame's trigger fires before a
// frame is delivered; frame tags are garbage.
struct TriggerStream {
  GroupAssembler a;
  Collected c;
  explicit TriggerStream(int max_wait_frames) : a(Options(max_wait_frames)) {}
  static GroupSyncOptions Options(int max_wait_frames) {
    GroupSyncOptions o;
    o.patterns.mode = PatternAssignerOptions::Mode::kTrigger;
    o.patterns.pattern_count = 5;
    o.patterns.frame_period_ns = kPeriod;
    o.max_wait_frames = max_wait_frames;
    o.sequence_origin = 0;
    return o;
  }
  static TriggerEvent Trigger(uint64_t s) { return {s, static_cast<int64_t>(s) * kPeriod, static_cast<int>(s % 5)}; }
};

TEST(GroupAssembler, TriggersDecideThePatternWhateverTheTagsSay) {
  TriggerStream t(2);
  for (uint64_t s = 0; s < 40; ++s) {
    if (s == 0) t.a.AddTrigger(TriggerStream::Trigger(0));
    t.a.AddTrigger(TriggerStream::Trigger(s + 1));
    if (s == 13) t.a.AddTrigger(TriggerStream::Trigger(s + 1));  // delivered twice
    t.a.Push(Frame(s, static_cast<int>((s * 3 + 1) % 5)), t.c.sink());
  }
  t.a.Finish(t.c.sink());
  EXPECT_EQ(t.c.ids.size(), 8u);
  EXPECT_EQ(t.a.pattern_counters().unknown, 0u);
  EXPECT_EQ(t.a.pattern_counters().duplicate_triggers, 1u);
  EXPECT_EQ(t.a.stats().frames_dropped, 0u);
}

TEST(GroupAssembler, ALateTriggerIsWaitedForUpToMaxWaitFrames) {
  // The trigger device stalls twice, then reports what it held, in counter
  // order: triggers 12 and 13 come with frame 13 (frame 11 and 12 wait one
  // and two frames for them), triggers 27..30 with frame 30 (three frames
  // late: frame 27 is decided without its trigger and group 25..29 lost).
  TriggerStream t(2);
  for (uint64_t s = 0; s < 40; ++s) {
    if (s == 0) t.a.AddTrigger(TriggerStream::Trigger(0));
    const bool held = (s >= 11 && s < 13) || (s >= 26 && s < 30);
    if (s == 13) {
      t.a.AddTrigger(TriggerStream::Trigger(12));
      t.a.AddTrigger(TriggerStream::Trigger(13));
    }
    if (s == 30)
      for (uint64_t k = 27; k <= 30; ++k) t.a.AddTrigger(TriggerStream::Trigger(k));
    if (!held) t.a.AddTrigger(TriggerStream::Trigger(s + 1));
    t.a.Push(Frame(s, 0), t.c.sink());
  }
  t.a.Finish(t.c.sink());
  EXPECT_EQ(t.c.starts(), (std::vector<uint64_t>{0, 5, 10, 15, 20, 30, 35}));
  EXPECT_EQ(t.a.stats().groups_dropped, 1u);
  EXPECT_GE(t.a.pattern_counters().no_trigger, 1u);
}

}  // namespace
}  // namespace articula::sync
