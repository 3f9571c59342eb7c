// Publisher: real ZeroMQ sockets on loopback. A subscriber decodes every
// depth field back (header, sizes, depth within half a unit, consecutive
// publish sequence); a subscriber that stops reading never blocks the
// publisher and sees gaps; a bad endpoint gives one clear error.
#include "daemon/publisher.h"

#include <cmath>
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
#include "pipeline/sim/performance.h"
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
  explicit Subscriber(const std::string& endpoint, int receive_hwm = 1000) {
    zmq_setsockopt(socket, ZMQ_RCVHWM, &receive_hwm, sizeof receive_hwm);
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
  const sim::Performance still(std::nullopt, sim::HeadMotionOptions(), 7);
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
