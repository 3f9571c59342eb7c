// LivenessWatch on synthetic time: a 200 Hz camera (4 frames per 20 ms
// sample) and one 3D frame per 5-frame group, with stalls of either counter,
// an idle source, start-up and a counter reset; the answer and its reason at
// exact millisecond offsets around the 1 s stall timeout.
#include "daemon/liveness.h"

#include <cstdint>

#include <gtest/gtest.h>

namespace articula::daemon {
namespace {

using std::chrono::milliseconds;
using Clock = LivenessWatch::Clock;

Clock::time_point At(int64_t ms) { return Clock::time_point() + milliseconds(ms); }

// Drives a watch like the daemon's main loop: a sample every 20 ms.
class Rig {
 public:
  explicit Rig(LivenessWatch* watch) : watch_(watch) {}

  // Runs from now_ms to end_ms (exclusive), camera and pipeline as told.
  void Run(int64_t end_ms, bool camera, bool output, bool expected = true) {
    for (; now_ms_ < end_ms; now_ms_ += 20) {
      if (camera) sample_.frames += 4;
      if (output && camera) sample_.frames_3d = sample_.frames / 5;
      sample_.source_expected = expected;
      watch_->Update(sample_, At(now_ms_));
    }
  }
  LivenessSample& sample() { return sample_; }

 private:
  LivenessWatch* watch_;
  LivenessSample sample_;
  int64_t now_ms_ = 0;
};

TEST(LivenessWatch, NotHealthyBeforeTheFirstSample) {
  LivenessWatch watch;
  EXPECT_EQ(watch.stall_timeout(), milliseconds(1000));
  EXPECT_FALSE(watch.Healthy(At(0)));
  EXPECT_EQ(watch.reason(), "no pipeline progress reported yet");
}

TEST(LivenessWatch, SteadyProgressIsHealthy) {
  LivenessWatch watch;
  Rig rig(&watch);
  for (int64_t t = 20; t <= 10'000; t += 20) {
    rig.Run(t, true, true);
    ASSERT_TRUE(watch.Healthy(At(t))) << "at " << t << " ms: " << watch.reason();
    ASSERT_EQ(watch.reason(), "");
  }
}

// Start-up: the clocks start at the first sample, so the camera gets a full
// stall timeout for its first frame.
TEST(LivenessWatch, StartUpGetsAFullTimeout) {
  LivenessWatch watch;
  watch.Update({}, At(500));
  EXPECT_TRUE(watch.Healthy(At(1500)));
  watch.Update({}, At(1500));
  EXPECT_FALSE(watch.Healthy(At(2000)));
  EXPECT_EQ(watch.reason(), "no camera frame for 1.5 s");
}

TEST(LivenessWatch, CameraStallIsNamedWithItsDuration) {
  LivenessWatch watch;
  Rig rig(&watch);
  rig.Run(2000, true, true);  // last frames counted at 1980 ms
  rig.Run(3000, false, false);
  EXPECT_TRUE(watch.Healthy(At(2980)));  // exactly the timeout: still alive
  EXPECT_FALSE(watch.Healthy(At(2981)));
  EXPECT_EQ(watch.reason(), "no camera frame for 1.0 s");
  rig.Run(3300, false, false);
  EXPECT_FALSE(watch.Healthy(At(3280)));
  EXPECT_EQ(watch.reason(), "no camera frame for 1.3 s");
  // Frames come back (and 3D frames with them): alive again at once.
  rig.Run(4000, false, false);
  rig.Run(4100, true, true);
  EXPECT_TRUE(watch.Healthy(At(4100)));
  EXPECT_EQ(watch.reason(), "");
}

// Healthy() judges at the time it is given, not at the last sample: samples
// that stop coming (a stuck main loop) do not freeze the answer at true.
TEST(LivenessWatch, JudgesAtTheTimeGiven) {
  LivenessWatch watch;
  Rig rig(&watch);
  rig.Run(1000, true, true);  // the last sample, at 980 ms
  EXPECT_TRUE(watch.Healthy(At(1980)));
  EXPECT_FALSE(watch.Healthy(At(5980)));
  EXPECT_EQ(watch.reason(), "no camera frame for 5.0 s");
}

TEST(LivenessWatch, FramesWithoutOutputIsAStall) {
  LivenessWatch watch;
  Rig rig(&watch);
  rig.Run(1000, true, true);  // last 3D frame at 980 ms
  rig.Run(2000, true, false);
  EXPECT_TRUE(watch.Healthy(At(1980)));
  EXPECT_FALSE(watch.Healthy(At(1981)));
  EXPECT_EQ(watch.reason(), "frames arriving but no 3D frame out for 1.0 s");
  rig.Run(3000, true, false);
  EXPECT_FALSE(watch.Healthy(At(2980)));
  EXPECT_EQ(watch.reason(), "frames arriving but no 3D frame out for 2.0 s");
  rig.Run(3020, true, true);
  EXPECT_TRUE(watch.Healthy(At(3020)));
}

// Both stop: the camera is what stalled, and that is what is named.
TEST(LivenessWatch, CameraStallIsNamedBeforeOutput) {
  LivenessWatch watch;
  Rig rig(&watch);
  rig.Run(1000, true, true);
  rig.Run(3000, false, false);
  EXPECT_FALSE(watch.Healthy(At(2980)));
  EXPECT_EQ(watch.reason(), "no camera frame for 2.0 s");
}

// After a camera stall the output clock starts when frames arrive again, not
// at the last 3D frame: resuming gets a full timeout, and a pipeline that
// stays silent is reported for the time frames have been arriving.
TEST(LivenessWatch, OutputClockStartsWhenFramesResume) {
  LivenessWatch watch;
  Rig rig(&watch);
  rig.Run(1000, true, true);    // last 3D frame at 980 ms
  rig.Run(6000, false, false);  // camera gone for 5 s
  rig.Run(6020, true, false);   // frames again from 6000 ms, no 3D frame
  EXPECT_TRUE(watch.Healthy(At(6000)));
  rig.Run(7000, true, false);
  EXPECT_TRUE(watch.Healthy(At(7000)));
  rig.Run(7200, true, false);
  EXPECT_FALSE(watch.Healthy(At(7200)));
  EXPECT_EQ(watch.reason(), "frames arriving but no 3D frame out for 1.2 s");
}

// A short gap in the frames (under the timeout) is not a resumption: the
// output clock keeps running from the last 3D frame.
TEST(LivenessWatch, ShortCameraGapDoesNotResetTheOutputClock) {
  LivenessWatch watch;
  Rig rig(&watch);
  rig.Run(1000, true, true);    // last 3D frame at 980 ms
  rig.Run(1500, false, false);  // 0.5 s without frames
  rig.Run(2500, true, false);
  EXPECT_FALSE(watch.Healthy(At(2480)));
  EXPECT_EQ(watch.reason(), "frames arriving but no 3D frame out for 1.5 s");
}

// A replay that ended is idle, not dead; when the source is expected to
// deliver again, the clocks start from that moment.
TEST(LivenessWatch, IdleSourceIsAliveAndRestartsTheClocks) {
  LivenessWatch watch;
  Rig rig(&watch);
  rig.Run(1000, true, true);
  rig.Run(61'000, false, false, /*expected=*/false);  // idle for a minute
  EXPECT_TRUE(watch.Healthy(At(61'000)));
  EXPECT_TRUE(watch.Healthy(At(120'000)));  // whatever the time since the last frame
  rig.Run(62'000, false, false, /*expected=*/true);  // expected from 61 000 ms, nothing comes
  EXPECT_TRUE(watch.Healthy(At(61'980)));
  EXPECT_FALSE(watch.Healthy(At(62'300)));
  EXPECT_EQ(watch.reason(), "no camera frame for 1.3 s");
}

// A rebuilt pipeline counts from 0 again: a counter going down is progress.
TEST(LivenessWatch, CounterResetCountsAsProgress) {
  LivenessWatch watch;
  Rig rig(&watch);
  rig.Run(2000, true, true);
  rig.sample() = LivenessSample{};
  watch.Update(rig.sample(), At(2900));
  watch.Update(rig.sample(), At(3800));
  EXPECT_TRUE(watch.Healthy(At(3800)));
  EXPECT_FALSE(watch.Healthy(At(3901)));
  EXPECT_EQ(watch.reason(), "no camera frame for 1.0 s");
}

TEST(LivenessWatch, StallTimeoutIsConfigurable) {
  LivenessWatch watch(milliseconds(250));
  Rig rig(&watch);
  rig.Run(1000, true, true);  // last sample at 980 ms
  EXPECT_TRUE(watch.Healthy(At(1230)));
  EXPECT_FALSE(watch.Healthy(At(1400)));
  EXPECT_EQ(watch.reason(), "no camera frame for 0.4 s");
}

}  // namespace
}  // namespace articula::daemon
