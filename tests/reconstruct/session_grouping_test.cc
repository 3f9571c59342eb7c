// A recording grouped offline as it was grouped live (pipeline/reconstruct/
// session_depth.h): by its recorded pattern sync, numbered from its
// recorded stream origin.
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/reconstruct/session_depth.h"
#include "tests/support/test_rig.h"

namespace articula::reconstruct {
namespace {

constexpr int64_t kPeriod = 5'000'000;

struct Written {
  std::string path;
  std::vector<uint64_t> first_sequences;  // of the groups a correct sync finds
};

// Frames first..first+count-1 of a 200 Hz stream whose pattern 0 falls on
// sequences that are multiples of 5; `tag` decides what each frame says its
// pattern is, and triggers (device order: the next frame's fires before a
// frame is delivered) carry the truth.
Written WriteSession(const std::string& name, const io::RigDescription& rig, uint64_t first, int count,
                     int (*tag)(uint64_t)) {
  Written w;
  w.path = (std::filesystem::temp_directory_path() / name).string();
  auto writer = io::SessionWriter::Create(w.path, rig);
  EXPECT_TRUE(writer) << writer.message();
  const auto trigger = [](uint64_t s) {
    return TriggerEvent{s, static_cast<int64_t>(s) * kPeriod, static_cast<int>(s % 5)};
  };
  for (uint64_t s = first; s < first + static_cast<uint64_t>(count); ++s) {
    if (s == first) {
      EXPECT_TRUE((*writer)->WriteTrigger(trigger(s)));
    }
    EXPECT_TRUE((*writer)->WriteTrigger(trigger(s + 1)));
    CameraFrame f;
    f.image = cv::Mat1b(rig.calibration.camera_size, uint8_t{0});
    f.sequence = s;
    f.sensor_time_ns = static_cast<int64_t>(s) * kPeriod;
    f.pattern_index = tag(s);
    EXPECT_TRUE((*writer)->WriteFrame(f));
    if (s % 5 == 0 && s + 4 < first + static_cast<uint64_t>(count)) w.first_sequences.push_back(s);
  }
  EXPECT_TRUE((*writer)->Close());
  return w;
}

struct Seen {
  std::vector<sync::FrameIdentity> ids;
  SessionDepthStats stats;
};

Seen Group(const std::string& path) {
  Seen seen;
  auto rig = ReadRig(path);
  EXPECT_TRUE(rig) << rig.message();
  auto stats = ForEachDepthField(path, *rig, Triangulator::Options(), nullptr,
                                 [&](const DepthFrame& f, bool*) {
                                   seen.ids.push_back(f.id);
                                   return Status::Ok();
                                 });
  EXPECT_TRUE(stats) << stats.message();
  if (stats) seen.stats = *stats;
  return seen;
}

int Garbage(uint64_t s) { return static_cast<int>((s * 7 + 3) % 5); }
int Truth(uint64_t s) { return static_cast<int>(s % 5); }

TEST(SessionGrouping, TriggerSyncIgnoresFrameTagsAndKeepsTheStreamsNumbering) {
  // A recording begun mid-stream (sequence 1003, mid-cycle) of a stream
  // whose first frame was sequence 0; the tags are wrong.
  io::RigDescription rig = ::articula::testing::DistortedPs32Rig("grouping");
  rig.sync.patterns.mode = sync::PatternAssignerOptions::Mode::kTrigger;
  rig.sync.patterns.frame_period_ns = kPeriod;
  rig.sync.sequence_origin = 0;
  const Written w = WriteSession("grouping_trigger.mcap", rig, 1003, 40, Garbage);
  const Seen seen = Group(w.path);
  ASSERT_EQ(seen.ids.size(), w.first_sequences.size());
  for (size_t k = 0; k < seen.ids.size(); ++k) {
    EXPECT_EQ(seen.ids[k].first_sequence, w.first_sequences[k]);
    EXPECT_EQ(seen.ids[k].index, w.first_sequences[k] / 5);  // 201, 202, ...
    EXPECT_EQ(seen.ids[k].sensor_time_ns, static_cast<int64_t>(w.first_sequences[k]) * kPeriod);
  }
  EXPECT_EQ(seen.ids.front().index, 201u);
  EXPECT_EQ(seen.stats.patterns.unknown, 0u);
  // 1003 and 1004 before the first pattern 0, 1040..1042 a partial group at the end.
  EXPECT_EQ(seen.stats.groups.frames_dropped, 5u);
  std::filesystem::remove(w.path);
}

TEST(SessionGrouping, TheSameFramesGroupedByTheirTagsDropEverything) {
  // Proof that the test above depends on the triggers: trusting the tags
  // finds no group.
  io::RigDescription rig = ::articula::testing::DistortedPs32Rig("grouping");
  rig.sync.sequence_origin = 0;
  const Written w = WriteSession("grouping_tags.mcap", rig, 1003, 40, Garbage);
  const Seen seen = Group(w.path);
  EXPECT_LT(seen.ids.size(), w.first_sequences.size() / 2);
  std::filesystem::remove(w.path);
}

TEST(SessionGrouping, ASessionWithoutSyncMetadataGroupsByTagsFromItsFirstFrame) {
  // As sessions were written before the recording described its sync: the
  // writer leaves the origin unset, so frames count from the first one.
  const io::RigDescription rig = ::articula::testing::DistortedPs32Rig("grouping");
  const Written w = WriteSession("grouping_old.mcap", rig, 700, 15, Truth);
  const Seen seen = Group(w.path);
  ASSERT_EQ(seen.ids.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(seen.ids[k].first_sequence, 700 + 5 * k);
    EXPECT_EQ(seen.ids[k].index, k);
  }
  std::filesystem::remove(w.path);
}

}  // namespace
}  // namespace articula::reconstruct
