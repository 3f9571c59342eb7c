// A recorded session as a FrameSource: every frame in recorded order with
// the triggers recorded with it, the end as an error naming the file, looping
// that continues sequence, trigger counter and sensor clock, pacing to the
// recorded rate (scaled), interruption, and refusals of files that are not
// replayable sessions.
#include <chrono>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "drivers/replay/session_source.h"
#include "pipeline/io/session.h"
#include "tests/support/test_rig.h"
#include "tests/support/test_data.h"

namespace articula::drivers {
namespace {

constexpr int64_t kPeriod = 5'000'000;  // 200 Hz

io::RigDescription Rig() { return ::articula::testing::DistortedPs32Rig("replay-test"); }

// `count` frames from sequence 1000, each image filled with its index, a
// trigger (counter 7000 + i) written just before each frame.
std::string WriteSession(const std::string& name, int count) {
  // A directory per session: each test runs in its own process, in parallel.
  const std::string path = (testing::TempDir("replay_" + name) / name).string();
  auto w = io::SessionWriter::Create(path, Rig());
  EXPECT_TRUE(w) << w.message();
  for (int i = 0; i < count; ++i) {
    CameraFrame f;
    f.image = cv::Mat1b(480, 640, static_cast<uint8_t>(i));
    f.sequence = 1000 + static_cast<uint64_t>(i);
    f.sensor_time_ns = 9'000'000'000 + kPeriod * i;
    f.pattern_index = i % 5;
    EXPECT_TRUE((*w)->WriteTrigger({7000 + static_cast<uint64_t>(i), f.sensor_time_ns, i % 5}));
    EXPECT_TRUE((*w)->WriteFrame(f));
  }
  EXPECT_TRUE((*w)->Close());
  return path;
}

void TakeAll(SessionSource* s, std::vector<TriggerEvent>* taken) {
  TriggerEvent t[8];
  for (int n = s->TakeTriggers(t, 8); n > 0; n = s->TakeTriggers(t, 8)) taken->insert(taken->end(), t, t + n);
}

TEST(SessionSource, DeliversEveryFrameInOrderWithItsTriggerThenEnds) {
  const std::string path = WriteSession("once.mcap", 23);
  auto s = SessionSource::Open(path, {.rate = 0});
  ASSERT_TRUE(s) << s.message();
  EXPECT_TRUE((*s)->has_triggers());
  EXPECT_EQ((*s)->rig().rig_id, "replay-test");
  CameraFrame f;
  std::vector<TriggerEvent> taken;
  for (int i = 0; i < 23; ++i) {
    ASSERT_TRUE((*s)->Next(&f)) << i;
    EXPECT_EQ(f.sequence, 1000u + i);
    EXPECT_EQ(f.sensor_time_ns, 9'000'000'000 + kPeriod * i);
    EXPECT_EQ(f.pattern_index, i % 5);
    ASSERT_EQ(f.image.size(), cv::Size(640, 480));
    EXPECT_EQ(f.image(240, 320), i);
    TakeAll(s->get(), &taken);
    // Its own trigger, and the next frame's when the reader has it (it
    // fired by the end of this frame's exposure); never a later one.
    ASSERT_GE(taken.size(), static_cast<size_t>(i) + 1) << i;
    ASSERT_LE(taken.size(), static_cast<size_t>(i) + 2) << i;
  }
  ASSERT_EQ(taken.size(), 23u);
  for (int i = 0; i < 23; ++i) {
    EXPECT_EQ(taken[i].sequence, 7000u + i);
    EXPECT_EQ(taken[i].time_ns, 9'000'000'000 + kPeriod * i);
  }
  const Status end = (*s)->Next(&f);
  ASSERT_FALSE(end);
  EXPECT_NE(end.message().find(path), std::string::npos) << end.message();
  EXPECT_FALSE((*s)->Next(&f));  // and stays ended
  EXPECT_EQ((*s)->delivered(), 23u);
}

TEST(SessionSource, LoopingContinuesSequenceTriggersAndClock) {
  const std::string path = WriteSession("loop.mcap", 10);
  auto s = SessionSource::Open(path, {.rate = 0, .loop = true});
  ASSERT_TRUE(s) << s.message();
  CameraFrame f;
  std::vector<TriggerEvent> taken;
  for (int i = 0; i < 35; ++i) {  // three and a half passes
    ASSERT_TRUE((*s)->Next(&f)) << i;
    EXPECT_EQ(f.sequence, 1000u + i);
    EXPECT_EQ(f.sensor_time_ns, 9'000'000'000 + kPeriod * i);
    EXPECT_EQ(f.image(0, 0), i % 10);
    TakeAll(s->get(), &taken);
  }
  ASSERT_GE(taken.size(), 35u);
  for (int i = 0; i < 35; ++i) {
    EXPECT_EQ(taken[i].sequence, 7000u + i);
    EXPECT_EQ(taken[i].time_ns, 9'000'000'000 + kPeriod * i);
    EXPECT_EQ(taken[i].pattern_index, (i % 10) % 5);
  }
  EXPECT_GE((*s)->passes(), 3u);
}

// Pacing follows the sensor clock divided by the rate; it is never faster.
// The upper bound only catches pacing gone wrong (several times too slow):
// a loaded CI machine can delay a few frames by tens of ms.
TEST(SessionSource, PacesToTheRecordedRateScaled) {
  const std::string path = WriteSession("paced.mcap", 41);  // 200 ms of sensor time
  for (const double rate : {1.0, 4.0}) {
    auto s = SessionSource::Open(path, {.rate = rate});
    ASSERT_TRUE(s) << s.message();
    CameraFrame f;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 41; ++i) ASSERT_TRUE((*s)->Next(&f));
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_GE(ms, 200.0 / rate - 1.0) << "rate " << rate;
    EXPECT_LE(ms, 2 * 200.0 / rate + 300.0) << "rate " << rate;
  }
}

TEST(SessionSource, InterruptEndsABlockedNext) {
  const std::string path = WriteSession("slow.mcap", 20);
  auto s = SessionSource::Open(path, {.rate = 0.001});  // 1000x slower: frame 2 due in 5 s
  ASSERT_TRUE(s) << s.message();
  CameraFrame f;
  ASSERT_TRUE((*s)->Next(&f));
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    (*s)->Interrupt();
  });
  const auto t0 = std::chrono::steady_clock::now();
  const Status st = (*s)->Next(&f);
  stopper.join();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(st);
  EXPECT_NE(st.message().find("interrupted"), std::string::npos) << st.message();
  EXPECT_FALSE((*s)->Next(&f));
  EXPECT_LT(ms, 1000.0);
}

// More than 64 triggers between two frames (a corrupt recording): the
// excess is dropped and counted, never held without bound.
TEST(SessionSource, AFloodOfTriggersIsCountedNotHeld) {
  const std::string path = (testing::TempDir("replay_flood") / "flood.mcap").string();
  {
    auto w = io::SessionWriter::Create(path, Rig());
    ASSERT_TRUE(w);
    for (uint64_t k = 0; k < 100; ++k) ASSERT_TRUE((*w)->WriteTrigger({k, 1000, 0}));
    CameraFrame f;
    f.image = cv::Mat1b(480, 640, uint8_t{0});
    f.sensor_time_ns = 1000;
    ASSERT_TRUE((*w)->WriteFrame(f));
    ASSERT_TRUE((*w)->Close());
  }
  auto s = SessionSource::Open(path, {.rate = 0});
  ASSERT_TRUE(s) << s.message();
  CameraFrame f;
  ASSERT_TRUE((*s)->Next(&f));
  std::vector<TriggerEvent> taken;
  TakeAll(s->get(), &taken);
  EXPECT_EQ(taken.size(), 64u);
  EXPECT_EQ((*s)->triggers_dropped(), 36u);
}

TEST(SessionSource, RefusesWhatIsNotAReplayableSession) {
  const auto dir = testing::TempDir("replay_bad");
  const std::string text = (dir / "notes.mcap").string();
  std::ofstream(text) << "not a session";
  auto a = SessionSource::Open(text, {});
  ASSERT_FALSE(a);
  EXPECT_NE(a.message().find(text), std::string::npos) << a.message();

  auto b = SessionSource::Open((dir / "missing.mcap").string(), {});
  ASSERT_FALSE(b);
  EXPECT_NE(b.message().find("missing.mcap"), std::string::npos) << b.message();

  const std::string empty = (dir / "empty.mcap").string();
  {
    auto w = io::SessionWriter::Create(empty, Rig());
    ASSERT_TRUE(w);
    ASSERT_TRUE((*w)->Close());
  }
  auto c = SessionSource::Open(empty, {});
  ASSERT_FALSE(c);
  EXPECT_NE(c.message().find("no camera frames"), std::string::npos) << c.message();

  auto d = SessionSource::Open(empty, {.rate = -1});
  ASSERT_FALSE(d);
  EXPECT_NE(d.message().find("rate"), std::string::npos) << d.message();
}

}  // namespace
}  // namespace articula::drivers
