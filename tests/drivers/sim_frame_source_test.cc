// The virtual rig as a FrameSource: frames in sensor order with their
// identity and trigger, the end of the session as an error, and pacing to
// the sensor clock when asked.
#include <chrono>

#include <gtest/gtest.h>

#include "drivers/sim/sim_frame_source.h"

namespace articula::drivers {
namespace {

TEST(SimFrameSource, DeliversFramesInOrderThenEnds) {
  const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 1);
  auto rig = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &still);
  ASSERT_TRUE(rig) << rig.message();
  SimFrameSource source(rig->get(), {12, false});
  CameraFrame f;
  for (uint64_t i = 0; i < 12; ++i) {
    ASSERT_TRUE(source.Next(&f));
    EXPECT_EQ(f.sequence, i);
    EXPECT_EQ(f.pattern_index, static_cast<int>(i % 5));
    EXPECT_EQ(f.sensor_time_ns, static_cast<int64_t>(i) * 5000000);  // 200 Hz
    EXPECT_EQ(f.image.size(), cv::Size(640, 480));
    EXPECT_EQ(source.last_trigger().sequence, i);
    EXPECT_EQ(source.last_trigger().time_ns, f.sensor_time_ns);
    EXPECT_EQ(source.last_trigger().pattern_index, f.pattern_index);
  }
  const Status end = source.Next(&f);
  ASSERT_FALSE(end);
  EXPECT_NE(end.message().find("end of the simulated session after 12 frames"), std::string::npos) << end.message();
}

TEST(SimFrameSource, PacedDeliveryFollowsTheSensorClock) {
  const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 1);
  auto rig = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &still);
  ASSERT_TRUE(rig) << rig.message();
  SimFrameSource source(rig->get(), {30, true});
  CameraFrame f;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 30; ++i) ASSERT_TRUE(source.Next(&f));
  // Frame 29 is exposed 145 ms after frame 0 and may not arrive earlier.
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(ms, 145.0);
}

}  // namespace
}  // namespace articula::drivers
