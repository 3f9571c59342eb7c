// Publisher: real ZeroMQ sockets on loopback. A subscriber decodes every
// depth field back (header, sizes, depth within half a unit, consecutive
// publish sequence); a subscriber that stops reading never blocks the
// publisher and sees gaps; a bad endpoint gives one clear error. Lossless:
// a slow subscriber gets every field while status still goes out, what is
// queued at Close still reaches it, and a stalled one holds a send only
// until the shutdown bound.
#include "daemon/publisher.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.h>

#include "articula/stream.pb.h"
#include "clients/stream/depth_stream.h"
#include "daemon/dataflow.h"
#include "drivers/sim/sim_frame_source.h"
#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"

namespace articula::daemon {
namespace {

// A slanted plane in front of the rig, on the pinhole grid of Kc, with the
// left quarter invalid.
DepthItem Plane(const Calibration& c, double z0) {
  DepthItem item;
  const cv::Size size = c.camera_size;
  const cv::Matx33d& k = c.camera_matrix;
  item.depth.points_mm.create(size);
  item.depth.valid.create(size);
  item.depth.texture.create(size);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const double z = z0 + 0.05 * x + 0.02 * y;
      const bool v = x >= size.width / 4;
      item.depth.points_mm(y, x) = v ? cv::Vec3f(static_cast<float>(z * (x - k(0, 2)) / k(0, 0)),
                                                 static_cast<float>(z * (y - k(1, 2)) / k(1, 1)), static_cast<float>(z))
                                     : cv::Vec3f(NAN, NAN, NAN);
      item.depth.valid(y, x) = v ? 255 : 0;
      item.depth.texture(y, x) = static_cast<uint8_t>((x + y) & 0xff);
    }
  return item;
}

struct Subscriber {
  void* context = zmq_ctx_new();
  void* socket = zmq_socket(context, ZMQ_SUB);
  // receive_buffer: the kernel's (SO_RCVBUF), 0 for the system's default.
  explicit Subscriber(const std::string& endpoint, int receive_hwm = 1000, int receive_buffer = 0) {
    zmq_setsockopt(socket, ZMQ_RCVHWM, &receive_hwm, sizeof receive_hwm);
    if (receive_buffer > 0) zmq_setsockopt(socket, ZMQ_RCVBUF, &receive_buffer, sizeof receive_buffer);
    zmq_setsockopt(socket, ZMQ_SUBSCRIBE, "depth", 5);
    EXPECT_EQ(zmq_connect(socket, endpoint.c_str()), 0) << zmq_strerror(zmq_errno());
  }
  ~Subscriber() {
    zmq_close(socket);
    zmq_ctx_term(context);
  }
  std::vector<std::string> Receive(int timeout_ms) { return stream::ReceiveMessage(socket, timeout_ms); }
};

PublisherOptions LoopbackOptions() {
  PublisherOptions o;
  o.endpoint = "tcp://127.0.0.1:*";
  o.rig_id = "test-rig";
  return o;
}

TEST(Publisher, ASubscriberDecodesEveryDepthField) {
  const Calibration calib = sim::DefaultRigCalibration();
  PublisherOptions options = LoopbackOptions();
  options.texture = true;
  options.send_hwm = 100;
  auto pub = Publisher::Create(options, calib);
  ASSERT_TRUE(pub) << pub.message();
  Subscriber sub((*pub)->endpoint());
  DepthItem item = Plane(calib, 500);
  // ZeroMQ's slow joiner: publish until the subscription has arrived.
  std::vector<std::string> first;
  for (int tries = 0; tries < 200 && first.empty(); ++tries) {
    ASSERT_TRUE((*pub)->PublishDepth(item, 0));
    first = sub.Receive(20);
  }
  ASSERT_EQ(first.size(), 4u);  // topic, header, depth, texture
  proto::DepthFieldHeader h0;
  ASSERT_TRUE(h0.ParseFromString(first[1]));
  for (uint64_t k = 1; k <= 20; ++k) {
    item.id.first_sequence = 5 * k;
    ASSERT_TRUE((*pub)->PublishDepth(item, k));
  }
  uint64_t expected_sequence = h0.publish_sequence() + 1;
  int received = 0;
  for (std::vector<std::string> parts; received < 20 && !(parts = sub.Receive(2000)).empty();) {
    ASSERT_EQ(parts.size(), 4u);
    EXPECT_EQ(parts[0], "depth");
    proto::DepthFieldHeader h;
    DepthField back;
    // Also checks that the payload sizes are the header's.
    ASSERT_TRUE(stream::DecodeDepthMessage(parts, &h, &back));
    if (h.frame_index() == 0) continue;  // a retry of the first
    EXPECT_EQ(h.publish_sequence(), expected_sequence++);
    EXPECT_EQ(h.rig_id(), "test-rig");
    EXPECT_EQ(h.first_sequence(), 5 * h.frame_index());
    EXPECT_GT(h.texture_bytes(), 0u);
    EXPECT_EQ(cv::norm(back.valid, item.depth.valid, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(back.texture, item.depth.texture, cv::NORM_INF), 0.0);
    double worst = 0;
    for (int y = 0; y < back.height(); y += 7)
      for (int x = back.width() / 4; x < back.width(); x += 7)
        worst = std::max(worst, static_cast<double>(std::abs(back.points_mm(y, x)[2] - item.depth.points_mm(y, x)[2])));
    EXPECT_LE(worst, 0.0101);  // half of the 0.02 mm unit, plus float rounding
    ++received;
  }
  EXPECT_EQ(received, 20);
}

// A subscriber that never reads: 1000 fields of 0.3 MB (a noise texture
// with each) are all sent at once, nothing waiting for it; the socket
// buffers hold a few MB, so most are dropped for it, and of what reaches it
// later the publish sequence shows the gaps.
TEST(Publisher, AStalledSubscriberNeverBlocksAndSeesGaps) {
  constexpr uint64_t kFields = 1000;
  const Calibration calib = sim::DefaultRigCalibration();
  PublisherOptions options = LoopbackOptions();
  options.send_hwm = 2;
  options.texture = true;
  auto pub = Publisher::Create(options, calib);
  ASSERT_TRUE(pub);
  Subscriber sub((*pub)->endpoint(), 2);
  DepthItem item = Plane(calib, 600);
  cv::randu(item.depth.texture, 0, 256);  // incompressible
  std::vector<std::string> first;
  for (int tries = 0; tries < 200 && first.empty(); ++tries) {
    ASSERT_TRUE((*pub)->PublishDepth(item, 0));
    first = sub.Receive(20);
  }
  ASSERT_FALSE(first.empty());
  for (uint64_t k = 1; k <= kFields; ++k) ASSERT_TRUE((*pub)->PublishDepth(item, k));
  int received = 0;
  uint64_t last = 0, gaps = 0;
  for (std::vector<std::string> parts; !(parts = sub.Receive(500)).empty();) {
    proto::DepthFieldHeader h;
    ASSERT_TRUE(h.ParseFromString(parts[1]));
    if (h.frame_index() == 0) continue;
    if (received > 0 && h.publish_sequence() != last + 1) ++gaps;
    last = h.publish_sequence();
    ++received;
  }
  std::printf("stalled subscriber: %d of %llu fields reached it, %llu gaps\n", received,
              static_cast<unsigned long long>(kFields), static_cast<unsigned long long>(gaps));
  EXPECT_LT(received, static_cast<int>(kFields / 2));
  EXPECT_GE(gaps + (last < (*pub)->published() - 1 ? 1 : 0), 1u);
}

// What a subscriber that takes `per_message` for each depth field received.
struct Received {
  int fields = 0;
  uint64_t gaps = 0;           // jumps in publish_sequence
  bool in_order = true;        // frame indices rising by one
  uint64_t first_index = 0, last_index = 0;
};

// Reads depth fields until none comes for quiet_ms, sleeping per_message
// after each (a slow consumer: its queues fill and stay full).
Received ReadSlowly(Subscriber& sub, std::chrono::milliseconds per_message, int quiet_ms) {
  Received r;
  uint64_t last_sequence = 0;
  for (std::vector<std::string> parts; !(parts = sub.Receive(quiet_ms)).empty();) {
    proto::DepthFieldHeader h;
    EXPECT_TRUE(h.ParseFromString(parts.at(1)));
    if (r.fields == 0) {
      r.first_index = h.frame_index();
    } else {
      if (h.publish_sequence() != last_sequence + 1) ++r.gaps;
      if (h.frame_index() != r.last_index + 1) r.in_order = false;
    }
    last_sequence = h.publish_sequence();
    r.last_index = h.frame_index();
    ++r.fields;
    std::this_thread::sleep_for(per_message);
  }
  return r;
}

// Until the publisher has seen `n` data subscriptions (it then reaches them).
void WaitForSubscribers(Publisher& pub, int n) {
  for (int tries = 0; tries < 1000 && pub.PollSubscriptions() < n; ++tries)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(pub.PollSubscriptions(), n);
}

// A field of about 300 kB (an incompressible texture), so that the kernel's
// socket buffers hold only a few and the publisher's queue (hwm 8) fills.
DepthItem NoisyField(const Calibration& calib) {
  DepthItem item = Plane(calib, 600);
  cv::randu(item.depth.texture, 0, 256);
  return item;
}

PublisherOptions LosslessOptions() {
  PublisherOptions o = LoopbackOptions();
  o.lossless = true;
  o.send_hwm = 8;
  o.texture = true;
  o.mesh = false;
  return o;
}

// 96 fields published as fast as the publisher goes to a subscriber taking
// 10 ms for each, with its own queue of 1: every one arrives, in order, no
// gap; meanwhile status keeps being sent from another thread (a waiting
// depth send does not hold the socket).
TEST(Publisher, LosslessWaitsForASlowSubscriberAndDropsNothing) {
  constexpr int kFields = 96;
  const Calibration calib = sim::DefaultRigCalibration();
  auto pub = Publisher::Create(LosslessOptions(), calib);
  ASSERT_TRUE(pub) << pub.message();
  Subscriber sub((*pub)->endpoint(), 1, 64 * 1024);
  WaitForSubscribers(**pub, 1);
  const DepthItem item = NoisyField(calib);
  std::atomic<bool> publishing{true};
  std::atomic<int> statuses{0};
  Status depth_error = Status::Ok(), status_error = Status::Ok();
  std::thread status_thread([&] {
    while (publishing.load()) {
      proto::DaemonStatus st;
      if (Status s = (*pub)->PublishStatus(&st); !s) status_error = s;
      ++statuses;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  std::thread depth_thread([&] {
    for (int k = 0; k < kFields; ++k)
      if (Status s = (*pub)->PublishDepth(item, static_cast<uint64_t>(k)); !s) depth_error = s;
    publishing = false;
  });
  const Received got = ReadSlowly(sub, std::chrono::milliseconds(10), 3000);
  depth_thread.join();
  status_thread.join();
  std::printf("lossless, slow subscriber: %d of %d fields, %llu gaps; %d status sends meanwhile\n", got.fields,
              kFields, static_cast<unsigned long long>(got.gaps), statuses.load());
  EXPECT_TRUE(depth_error) << depth_error.message();
  EXPECT_TRUE(status_error) << status_error.message();
  EXPECT_EQ(got.fields, kFields);
  EXPECT_EQ(got.gaps, 0u);
  EXPECT_TRUE(got.in_order);
  EXPECT_EQ(got.first_index, 0u);
  EXPECT_EQ((*pub)->published(), static_cast<uint64_t>(kFields));
  EXPECT_EQ((*pub)->unsent(), 0u);
  // The depth sends waited about 1 s in all; status was never held that long.
  EXPECT_GE(statuses.load(), 10);
}

// Everything is published (the last ones queued in the publisher and the
// sockets' buffers), then the publisher is closed and destroyed at once
// while the subscriber is still far behind: what was queued still reaches
// it within the linger, and Close reports nothing lost.
TEST(Publisher, MessagesQueuedAtCloseStillReachASlowSubscriber) {
  constexpr int kFields = 64;
  const Calibration calib = sim::DefaultRigCalibration();
  PublisherOptions options = LosslessOptions();
  options.linger_s = 30;  // far more than the ~1 s it needs
  auto pub = Publisher::Create(options, calib);
  ASSERT_TRUE(pub) << pub.message();
  Subscriber sub((*pub)->endpoint(), 1, 64 * 1024);
  WaitForSubscribers(**pub, 1);
  const DepthItem item = NoisyField(calib);
  Received got;
  std::thread reader([&] { got = ReadSlowly(sub, std::chrono::milliseconds(10), 3000); });
  for (int k = 0; k < kFields; ++k) ASSERT_TRUE((*pub)->PublishDepth(item, static_cast<uint64_t>(k)));
  const std::string lost = (*pub)->Close();
  EXPECT_EQ(lost, "");
  pub->reset();
  reader.join();
  EXPECT_EQ(got.fields, kFields);
  EXPECT_EQ(got.gaps, 0u);
  EXPECT_TRUE(got.in_order);
}

// A subscriber that never reads: a lossless send waits for it, but only
// until the shutdown bound (StartLinger, from another thread, as the
// daemon's Shutdown does); the message given up is counted and Close says
// so in one line. A status send meanwhile is skipped, not held. Close with
// no subscriber returns well within the linger.
TEST(Publisher, AStalledSubscriberHoldsALosslessSendOnlyUntilTheShutdownBound) {
  const Calibration calib = sim::DefaultRigCalibration();
  PublisherOptions options = LosslessOptions();
  options.linger_s = 0.5;
  auto pub = Publisher::Create(options, calib);
  ASSERT_TRUE(pub) << pub.message();
  Subscriber stalled((*pub)->endpoint(), 1, 64 * 1024);
  zmq_setsockopt(stalled.socket, ZMQ_SUBSCRIBE, "status", 6);
  WaitForSubscribers(**pub, 1);
  const DepthItem item = NoisyField(calib);
  std::atomic<int> done{0};
  std::thread depth_thread([&] {
    for (int k = 0; k < 64; ++k) {
      EXPECT_TRUE((*pub)->PublishDepth(item, static_cast<uint64_t>(k)));
      ++done;
    }
  });
  // Until the queues are full and a send waits.
  for (int last = -1; last != done.load();) {
    last = done.load();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  EXPECT_LT(done.load(), 64);
  // Status never waits: refused by the full queue, it is skipped.
  proto::DaemonStatus status;
  EXPECT_TRUE((*pub)->PublishStatus(&status));
  EXPECT_EQ((*pub)->status_skipped(), 1u);
  (*pub)->StartLinger();
  depth_thread.join();  // every wait gives up once the 0.5 s are over
  EXPECT_GE((*pub)->unsent(), 1u);
  EXPECT_EQ((*pub)->published(), 64u);  // given-up messages take their sequence too
  const std::string lost = (*pub)->Close();
  std::printf("stalled lossless subscriber, at close: %s\n", lost.c_str());
  EXPECT_NE(lost.find("ran out"), std::string::npos) << lost;
  EXPECT_NE(lost.find(std::to_string((*pub)->unsent()) + " depth/mesh/registration/viseme message(s) never sent"),
            std::string::npos)
      << lost;
  EXPECT_FALSE((*pub)->PublishDepth(item, 64));  // closed

  PublisherOptions alone = LosslessOptions();
  alone.linger_s = 30;
  auto quiet = Publisher::Create(alone, calib);
  ASSERT_TRUE(quiet);
  for (int k = 0; k < 20; ++k) ASSERT_TRUE((*quiet)->PublishDepth(item, static_cast<uint64_t>(k)));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ((*quiet)->Close(), "");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
}

TEST(Publisher, ABadEndpointGivesOneClearError) {
  PublisherOptions options;
  options.endpoint = "carrier-pigeon://roof";
  auto pub = Publisher::Create(options, sim::DefaultRigCalibration());
  ASSERT_FALSE(pub);
  EXPECT_NE(pub.message().find("cannot bind carrier-pigeon://roof"), std::string::npos) << pub.message();
}

}  // namespace
}  // namespace articula::daemon

namespace articula::daemon {
namespace {

// The stages and the publisher together on the virtual rig (lossless): a
// subscriber on loopback receives every 3D frame, in order, each within
// half a unit of the depth offline reconstruction gives.
TEST(Publisher, TheStagesPublishEveryThreeDFrameOfTheVirtualRig) {
  constexpr uint64_t kGroups = 6;
  const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 7);
  sim::RigSimulatorOptions rig_options;
  rig_options.seed = 9;
  // Offline, as `articula reconstruct`.
  auto offline_rig = sim::RigSimulator::Create(rig_options, &still);
  ASSERT_TRUE(offline_rig);
  auto codec = codec::CreateCodec((*offline_rig)->codec());
  auto triangulator = Triangulator::Create((*offline_rig)->calibration());
  std::vector<DepthField> expected(kGroups);
  for (uint64_t g = 0; g < kGroups; ++g) {
    std::vector<cv::Mat> images;
    for (uint64_t j = 0; j < 5; ++j) {
      CameraFrame f;
      (*offline_rig)->RenderFrame(5 * g + j, &f);
      images.push_back(f.image);
    }
    codec::DecodedGroup decoded;
    ASSERT_TRUE((*codec)->Decode(images, &decoded));
    ASSERT_TRUE(triangulator->Triangulate(&decoded, &expected[g]));
  }

  auto rig = sim::RigSimulator::Create(rig_options, &still);
  ASSERT_TRUE(rig);
  PublisherOptions options = LoopbackOptions();
  options.send_hwm = 100;
  auto pub = Publisher::Create(options, (*rig)->calibration());
  ASSERT_TRUE(pub);
  Subscriber sub((*pub)->endpoint());
  {  // the slow joiner: wait until a probe arrives
    const DepthItem probe = Plane((*rig)->calibration(), 500);
    std::vector<std::string> first;
    for (int tries = 0; tries < 200 && first.empty(); ++tries) {
      ASSERT_TRUE((*pub)->PublishDepth(probe, UINT64_MAX));
      first = sub.Receive(20);
    }
    ASSERT_FALSE(first.empty());
  }
  drivers::SimFrameSource source(rig->get(), {5 * kGroups, false});
  DataflowOptions flow_options;
  flow_options.lossless = true;
  Status publish_error = Status::Ok();
  auto flow = Dataflow::Create((*rig)->calibration(), (*rig)->codec(), &source,
                               [&](const DepthItem& item, const OutputTiming&) {
                                 if (Status s = (*pub)->PublishDepth(item, item.id.first_sequence / 5); !s) publish_error = s;
                               },
                               flow_options);
  ASSERT_TRUE(flow);
  (*flow)->Start();
  (void)(*flow)->Wait();
  ASSERT_TRUE(publish_error) << publish_error.message();
  uint64_t next = 0;
  for (std::vector<std::string> parts; next < kGroups && !(parts = sub.Receive(2000)).empty();) {
    proto::DepthFieldHeader h;
    DepthField back;
    ASSERT_TRUE(stream::DecodeDepthMessage(parts, &h, &back));
    if (h.frame_index() == UINT64_MAX) continue;  // a probe
    ASSERT_EQ(h.frame_index(), next) << "3D frames out of order or missing";
    const DepthField& want = expected[next];
    int valid_same = 0, n = 0;
    double worst = 0;
    for (int y = 0; y < back.height(); ++y)
      for (int x = 0; x < back.width(); ++x) {
        const bool v = want.valid(y, x) != 0;
        valid_same += v == (back.valid(y, x) != 0);
        ++n;
        if (v) worst = std::max(worst, static_cast<double>(std::abs(back.points_mm(y, x)[2] - want.points_mm(y, x)[2])));
      }
    EXPECT_EQ(valid_same, n) << "3D frame " << next;
    EXPECT_LE(worst, 0.0101) << "3D frame " << next;
    ++next;
  }
  EXPECT_EQ(next, kGroups);
}

}  // namespace
}  // namespace articula::daemon
