// DecodeStage: the daemon's stages in a chain (capture, sync, decode) on the
// virtual rig give byte for byte the depth fields that offline
// reconstruction (GroupAssembler, the same codec and triangulator) gives;
// when decode is behind, the newest group wins; a group the triangulator
// refuses is counted and its frames still go back.
#include "daemon/decode_stage.h"

#include <cstring>
#include <map>
#include <thread>

#include <gtest/gtest.h>

#include "daemon/ingest.h"
#include "drivers/sim/sim_frame_source.h"
#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/sync/group_assembler.h"

namespace articula::daemon {
namespace {

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

struct Pipeline {
  std::unique_ptr<codec::Codec> codec;
  std::unique_ptr<Triangulator> triangulator;
  explicit Pipeline(const sim::RigSimulator& rig) {
    codec = std::move(*codec::CreateCodec(rig.codec()));
    triangulator = std::make_unique<Triangulator>(std::move(*Triangulator::Create(rig.calibration(), {})));
  }
};

TEST(DecodeStage, TheDaemonsDepthFieldsAreTheOfflineOnes) {
  constexpr uint64_t kGroups = 8, kFrames = kGroups * 5;
  const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 3);  // the head sways
  sim::RigSimulatorOptions options;
  options.seed = 5;

  // Offline: the frames, grouped and reconstructed as `articula reconstruct` does.
  auto offline_rig = sim::RigSimulator::Create(options, &still);
  ASSERT_TRUE(offline_rig) << offline_rig.message();
  Pipeline offline(**offline_rig);
  sync::GroupAssembler assembler(5);
  std::map<uint64_t, DepthField> expected;
  const auto reconstruct = [&](sync::PatternGroup& group) {
    std::vector<cv::Mat> images;
    for (const auto& g : group.frames) images.push_back(g.image);
    codec::DecodedGroup decoded;
    ASSERT_TRUE(offline.codec->Decode(images, &decoded));
    ASSERT_TRUE(offline.triangulator->Triangulate(&decoded, &expected[group.id.first_sequence]));
  };
  for (uint64_t i = 0; i < kFrames; ++i) {
    CameraFrame f;
    (*offline_rig)->RenderFrame(i, &f);
    assembler.Push(f, reconstruct);
  }
  ASSERT_EQ(expected.size(), kGroups);

  // The daemon's stages, lossless, the capture stage on its own thread.
  auto rig = sim::RigSimulator::Create(options, &still);
  ASSERT_TRUE(rig);
  Pipeline live(**rig);
  drivers::SimFrameSource source(rig->get(), {kFrames, false});
  FramePool frames(12, (*rig)->calibration().camera_size);
  SpscRing<int> to_sync(8);
  SpscRing<SlotGroup> to_decode(2), back_to_sync(4);
  DepthPool depths(3, [](DepthItem&) {});
  SpscRing<int> to_next(4);
  Ingest ingest(&source, &frames, &to_sync, {.lossless = true});
  SyncStage sync(5, &frames, &to_sync, &to_decode, &back_to_sync, true);
  DecodeStage decode(live.codec.get(), live.triangulator.get(), &frames, &to_decode, &back_to_sync, &depths, &to_next,
                     true);
  std::atomic<bool> captured{false};
  std::thread capture([&] {
    (void)ingest.Run();  // ends with the source's end
    captured = true;
  });
  uint64_t received = 0, identical = 0;
  for (int idle = 0; idle < 1000;) {
    const bool worked = sync.Step() | decode.Step();
    int slot = -1;
    if (to_next.TryPop(&slot)) {  // the next stage: compare, free the slot
      const DepthItem& item = depths.item(slot);
      const auto it = expected.find(item.id.first_sequence);
      identical += it != expected.end() && SameBytes(item.depth.points_mm, it->second.points_mm) &&
                   SameBytes(item.depth.valid, it->second.valid) && SameBytes(item.depth.texture, it->second.texture);
      ++received;
      depths.Release(slot);
      continue;
    }
    idle = (worked || !captured.load()) ? 0 : idle + 1;
  }
  capture.join();
  sync.Finish();
  EXPECT_EQ(received, kGroups);
  EXPECT_EQ(identical, kGroups);
  EXPECT_EQ(ingest.counters().dropped_no_slot.load() + ingest.counters().dropped_queue_full.load(), 0u);
  EXPECT_EQ(decode.counters().skipped_behind.load(), 0u);
  // Every frame slot came back, but the one capture took for a 41st frame.
  EXPECT_EQ(frames.free_slots(), 12 - (ingest.held_slot() >= 0 ? 1 : 0));
}

// Three groups wait when decode runs: it decodes the newest, hands the two
// older ones back unprocessed and counts them.
TEST(DecodeStage, TheNewestGroupWinsWhenDecodeIsBehind) {
  const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 0);
  auto rig = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &still);
  ASSERT_TRUE(rig);
  Pipeline p(**rig);
  FramePool frames(20, (*rig)->calibration().camera_size);
  SpscRing<SlotGroup> to_decode(4), back(8);
  DepthPool depths(2, [](DepthItem&) {});
  SpscRing<int> to_next(2);
  DecodeStage decode(p.codec.get(), p.triangulator.get(), &frames, &to_decode, &back, &depths, &to_next);
  for (uint64_t g = 0; g < 3; ++g) {
    SlotGroup group;
    group.count = 5;
    group.id.first_sequence = 5 * g;
    for (int j = 0; j < 5; ++j) {
      group.slots[static_cast<size_t>(j)] = frames.TryAcquire();
      (*rig)->RenderFrame(5 * g + j, &frames.frame(group.slots[static_cast<size_t>(j)]));
    }
    ASSERT_TRUE(to_decode.TryPush(group));
  }
  EXPECT_TRUE(decode.Step());
  EXPECT_FALSE(decode.Step());  // nothing left
  EXPECT_EQ(decode.counters().groups.load(), 1u);
  EXPECT_EQ(decode.counters().skipped_behind.load(), 2u);
  int slot = -1;
  ASSERT_TRUE(to_next.TryPop(&slot));
  EXPECT_EQ(depths.item(slot).id.first_sequence, 10u);  // the newest
  EXPECT_GT(depths.item(slot).depth.CountValid(), 50000);  // the face, reconstructed
  EXPECT_EQ(back.size(), 3u);  // all three groups' frames handed back
}

// Frames of the wrong size for the rig's calibration: the triangulator
// refuses the group; it is counted, the error kept, the frames handed back.
TEST(DecodeStage, ARefusedGroupIsCountedAndItsFramesGoBack) {
  const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 0);
  auto rig = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &still);
  ASSERT_TRUE(rig);
  Pipeline p(**rig);
  FramePool frames(5, cv::Size(64, 48));
  SpscRing<SlotGroup> to_decode(2), back(4);
  DepthPool depths(1, [](DepthItem&) {});
  SpscRing<int> to_next(2);
  DecodeStage decode(p.codec.get(), p.triangulator.get(), &frames, &to_decode, &back, &depths, &to_next);
  SlotGroup group;
  group.count = 5;
  for (int j = 0; j < 5; ++j) group.slots[static_cast<size_t>(j)] = frames.TryAcquire();
  ASSERT_TRUE(to_decode.TryPush(group));
  EXPECT_TRUE(decode.Step());
  EXPECT_EQ(decode.counters().failed.load(), 1u);
  EXPECT_FALSE(decode.last_error().empty());
  std::printf("refused: %s\n", decode.last_error().c_str());
  EXPECT_EQ(back.size(), 1u);
  EXPECT_EQ(to_next.size(), 0u);
}

TEST(DecodeStage, RejectsABackRingThatCouldOverflow) {
  const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 0);
  auto rig = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &still);
  ASSERT_TRUE(rig);
  Pipeline p(**rig);
  FramePool frames(5, cv::Size(64, 48));
  SpscRing<SlotGroup> to_decode(4), back(4);
  DepthPool depths(1, [](DepthItem&) {});
  SpscRing<int> to_next(2);
  EXPECT_THROW(DecodeStage(p.codec.get(), p.triangulator.get(), &frames, &to_decode, &back, &depths, &to_next),
               std::invalid_argument);
}

}  // namespace
}  // namespace articula::daemon
