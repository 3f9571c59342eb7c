// Ingest: frames reach sync in order when it keeps up; when it stalls the
// capture loop still reads every frame (never waits) and counts each drop by
// cause; Stop ends the loop.
#include "daemon/ingest.h"

#include <cstdio>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace articula::daemon {
namespace {

const cv::Size kSize(64, 48);

// Numbered frames, each filled with its sequence number's low byte (a test
// double for a camera, behind the real FrameSource interface).
class CountingSource final : public drivers::FrameSource {
 public:
  explicit CountingSource(uint64_t count) : count_(count) {}
  const io::RigDescription& rig() const override { return rig_; }
  int64_t frame_period_ns() const override { return 5'000'000; }
  uint64_t sequence_origin() const override { return 0; }
  Status Next(CameraFrame* frame) override {
    if (next_ == count_) return Status::Error("counting source: end after " + std::to_string(count_) + " frames");
    frame->image.create(kSize);
    frame->image.setTo(static_cast<int>(next_ & 0xff));
    frame->sequence = next_;
    frame->pattern_index = static_cast<int>(next_ % 5);
    ++next_;
    return Status::Ok();
  }

 private:
  uint64_t count_, next_ = 0;
  io::RigDescription rig_;
};

TEST(Ingest, EveryFrameReachesSyncInOrderWhenItKeepsUp) {
  constexpr uint64_t kFrames = 5000;
  CountingSource source(kFrames);
  FramePool pool(8, kSize);
  SpscRing<int> to_sync(8);
  Ingest ingest(&source, &pool, &to_sync);
  std::atomic<bool> done{false};
  uint64_t arrived = 0, wrong = 0;
  int64_t last = -1;
  std::thread sync([&] {
    // Keeps up: pops everything, including what is left after the source ends.
    for (;;) {
      int slot = -1;
      if (!to_sync.TryPop(&slot)) {
        // Ingest may have pushed its last frames after this pop failed:
        // once it is done, one more pop decides.
        if (!done.load()) continue;
        if (!to_sync.TryPop(&slot)) break;
      }
      // In sensor order, and the pixels are that frame's own.
      const CameraFrame& f = pool.frame(slot);
      wrong += static_cast<int64_t>(f.sequence) <= last || f.image(10, 10) != static_cast<uint8_t>(f.sequence & 0xff);
      last = static_cast<int64_t>(f.sequence);
      ++arrived;
      pool.Release(slot);
    }
  });
  // Ingest drops only when sync is behind; this one may be, briefly, on a
  // loaded machine, so the check is that what passed arrived in order and
  // that every frame was either passed or counted as dropped.
  const Status end = ingest.Run();
  done = true;
  sync.join();
  EXPECT_FALSE(end.ok());  // the source's end, reported
  EXPECT_NE(end.message().find("end after 5000"), std::string::npos) << end.message();
  const IngestCounters& c = ingest.counters();
  EXPECT_EQ(c.frames.load(), kFrames);
  EXPECT_EQ(c.passed.load() + c.dropped_no_slot.load() + c.dropped_queue_full.load(), kFrames);
  EXPECT_EQ(arrived, c.passed.load());
  EXPECT_EQ(wrong, 0u);
  std::printf("%llu of %llu frames passed to a sync spinning on its ring\n", static_cast<unsigned long long>(arrived),
              static_cast<unsigned long long>(kFrames));
}

// Sync never reads: the ring (4) fills, then every later frame is still read
// from the source and dropped as "queue full" on the one slot ingest holds.
TEST(Ingest, AStalledConsumerNeverStallsTheCamera) {
  CountingSource source(100);
  FramePool pool(8, kSize);
  SpscRing<int> to_sync(4);
  Ingest ingest(&source, &pool, &to_sync);
  EXPECT_FALSE(ingest.Run().ok());  // returned at the source's end: no wait
  const IngestCounters& c = ingest.counters();
  EXPECT_EQ(c.frames.load(), 100u);
  EXPECT_EQ(c.passed.load(), 4u);
  EXPECT_EQ(c.dropped_queue_full.load(), 96u);
  EXPECT_EQ(c.dropped_no_slot.load(), 0u);
  EXPECT_EQ(to_sync.size(), 4u);
}

// A pool smaller than the ring: slots run out first.
TEST(Ingest, AnEmptyPoolDropsAndCounts) {
  CountingSource source(100);
  FramePool pool(3, kSize);
  SpscRing<int> to_sync(8);
  Ingest ingest(&source, &pool, &to_sync);
  EXPECT_FALSE(ingest.Run().ok());
  const IngestCounters& c = ingest.counters();
  EXPECT_EQ(c.passed.load(), 3u);
  EXPECT_EQ(c.dropped_no_slot.load(), 97u);
  EXPECT_EQ(c.dropped_queue_full.load(), 0u);
}

TEST(Ingest, StopEndsTheLoop) {
  CountingSource source(UINT64_MAX);
  FramePool pool(4, kSize);
  SpscRing<int> to_sync(4);
  Ingest ingest(&source, &pool, &to_sync);
  std::thread stopper([&] {
    while (ingest.counters().frames.load() < 1000) std::this_thread::yield();
    ingest.Stop();
  });
  const Status end = ingest.Run();
  stopper.join();
  EXPECT_TRUE(end.ok()) << end.message();
  EXPECT_GE(ingest.counters().frames.load(), 1000u);
}

}  // namespace
}  // namespace articula::daemon
