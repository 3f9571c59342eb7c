// articulad's "viseme" topic, end to end: a viseme space trained with the
// CLI (`articula train --components 10 --pca-every 2`) on one second of the
// virtual rig's talking head ("hello there", `articula simulate`), then the
// Daemon in-process with its real sockets (ZeroMQ over ipc) replaying that
// session losslessly with live registration to the space's own reference
// (the session's 3D frame 0 on articula register's 0.5 mm grid) and
// viseme_space set. One subscriber to "registration" and "viseme":
//  - one viseme message right after each registration message, with the
//    same 3D frame, every 3D frame of the session, no gaps;
//  - the coordinates (as many as the space's components) are the offline
//    projection (ShapeVectorOf, model::Project) of the shape the received
//    registration message carries, to within what its 0.01 mm rounding and
//    float arithmetic allow (the tolerance is derived below), and they are
//    the trainer's own coordinates of the same frames (registered offline
//    to the same reference with the same policy, from the full shape);
//  - the nearest phone is one of the space's clusters, its viseme class
//    the space's, and it and the distance are NearestCluster's on the
//    received coordinates;
//  - the control socket's schemas list VisemeFrame.
// And bad viseme config (a space trained on another reference, no live
// registration, a missing or corrupt space file) is refused at start with
// one error naming the field (exit 2).
#include <sys/file.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>
#include <zmq.h>

#include "articula/registration.pb.h"
#include "articula/stream.pb.h"
#include "clients/stream/control_client.h"
#include "clients/stream/depth_stream.h"
#include "daemon/daemon.h"
#include "pipeline/model/viseme_projector.h"
#include "pipeline/model/viseme_space_file.h"
#include "tests/daemon/daemon_process.h"

namespace articula::daemon {
namespace {

namespace fs = std::filesystem;
using testing::Read;
using testing::RunCli;
using testing::RunDaemon;
using TempDir = testing::ScratchDir;

const std::string& Session() { return testing::HelloSession(); }

// The space, trained once for all the test processes ctest runs at once
// (as HelloSession: under a lock, next to the session it is trained on).
const std::string& Space() {
  static const std::string path = [] {
    const fs::path dir = fs::path(Session()).parent_path();
    const fs::path space = dir / "hello_space.mcap";
    const int lock = open((dir / "space.lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    flock(lock, LOCK_EX);
    if (!fs::exists(space)) {
      const int code = RunCli({"train", Session(), "-o", space.string(), "--components", "10", "--pca-every", "2"},
                              dir / "train.txt");
      EXPECT_EQ(code, 0) << Read(dir / "train.txt");
    }
    flock(lock, LOCK_UN);
    close(lock);
    return space.string();
  }();
  return path;
}

template <typename T>
std::vector<T> Array(const std::string& bytes) {
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

struct Received {
  proto::RegistrationReference reference;
  std::vector<proto::RegisteredFrame> registrations;
  std::vector<proto::VisemeFrame> visemes;
  int out_of_order = 0;  // a viseme message not right after its frame's registration
  std::string schemas;
  proto::DaemonStatus status;
  double seconds = 0;
};

Received RunWithViseme(const fs::path& dir) {
  Received got;
  const auto t0 = std::chrono::steady_clock::now();
  Config c;
  c.source = "replay";
  c.replay_path = Session();
  c.lossless = true;  // every 3D frame registered and projected, in order, as fast as it goes
  c.replay_rate = 0;
  c.publish_endpoint = "ipc://" + (dir / "pub").string();
  c.control_endpoint = "ipc://" + (dir / "ctl").string();
  c.publish_hwm = 100000;
  c.wait_subscribers = 2;  // ours, to "registration" and to "viseme"
  c.registration_reference = Session();
  c.registration_frame = 0;
  c.registration_cell_mm = 0.5;  // the grid `articula train` registers on
  c.viseme_space = Space();
  auto d = Daemon::Create(c);
  EXPECT_TRUE(d) << d.message();
  if (!d) return got;
  void* ctx = zmq_ctx_new();
  void* sub = zmq_socket(ctx, ZMQ_SUB);
  zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "registration", 12);
  zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "viseme", 6);
  zmq_connect(sub, c.publish_endpoint.c_str());
  (*d)->Start();
  std::atomic<bool> stop{false};
  std::thread main_loop([&] {
    while (!stop.load() && !(*d)->finished()) (*d)->Tick(5);
  });
  {
    stream::ControlClient ctl(c.control_endpoint);
    proto::ControlRequest request;
    request.mutable_schemas();
    auto reply = ctl.Request(request);
    EXPECT_TRUE(reply && reply->ok()) << (reply ? reply->error() : reply.message());
    if (reply) got.schemas = reply->schemas();
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::string last_topic;
  while (std::chrono::steady_clock::now() < until) {
    const bool finished = (*d)->finished();
    const auto parts = stream::ReceiveMessage(sub, 200);
    if (parts.empty()) {
      if (finished) break;
      continue;
    }
    EXPECT_EQ(parts.size(), 2u);
    if (parts.size() != 2) continue;
    if (parts[0] == "registration_reference") {
      EXPECT_TRUE(got.reference.ParseFromString(parts[1]));
    } else if (parts[0] == "registration") {
      proto::RegisteredFrame f;
      EXPECT_TRUE(f.ParseFromString(parts[1]));
      got.registrations.push_back(std::move(f));
    } else if (parts[0] == "viseme") {
      proto::VisemeFrame v;
      EXPECT_TRUE(v.ParseFromString(parts[1]));
      if (last_topic != "registration" || got.registrations.empty() ||
          got.registrations.back().frame_index() != v.frame_index())
        ++got.out_of_order;
      got.visemes.push_back(std::move(v));
    } else {
      ADD_FAILURE() << "unexpected topic " << parts[0];
    }
    last_topic = parts[0];
  }
  stop = true;
  main_loop.join();
  const Status end = (*d)->Shutdown();
  EXPECT_NE(end.message().find("end of"), std::string::npos) << end.message();
  got.status = (*d)->Report();
  const int linger = 0;
  zmq_setsockopt(sub, ZMQ_LINGER, &linger, sizeof linger);
  zmq_close(sub);
  zmq_ctx_term(ctx);
  got.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return got;
}

TEST(DaemonViseme, PublishesEachRegisteredFrameProjectedIntoTheSpace) {
  auto space = model::ReadVisemeSpace(Space());
  ASSERT_TRUE(space) << space.message();
  const int k = space->components();
  ASSERT_EQ(k, 10);  // --components 10: the session's 20 PCA samples have the rank for them
  ASSERT_GT(space->clusters.size(), 2u);

  TempDir dir("_viseme");
  const Received got = RunWithViseme(dir.path);
  const proto::DaemonStatus& s = got.status;
  std::fprintf(stderr, "viseme: %zu registrations, %zu viseme messages in %.1f s; projection p50 %.3f ms p99 %.3f ms "
               "(%d components, %zu shape vertices)\n",
               got.registrations.size(), got.visemes.size(), got.seconds, s.viseme_compute_p50_ms(),
               s.viseme_compute_p99_ms(), k, space->shape_vertices());

  // The daemon registers to the space's reference (the startup check), and
  // tells subscribers so.
  EXPECT_EQ(model::ReferenceDifference(got.reference, space->reference), "");

  // One viseme message per registration, right after it, for every 3D frame.
  EXPECT_TRUE(s.viseme());
  ASSERT_EQ(s.registration_dropped_behind(), 0u);
  ASSERT_EQ(got.registrations.size(), 40u) << s.registration_error();
  ASSERT_EQ(got.visemes.size(), got.registrations.size());
  EXPECT_EQ(got.out_of_order, 0);
  EXPECT_EQ(s.viseme_published(), got.visemes.size());
  EXPECT_EQ(s.registration_published(), got.registrations.size());
  EXPECT_GT(s.viseme_compute_p50_ms(), 0);

  const uint32_t n = got.reference.vertex_count();
  const std::vector<float> reference = Array<float>(got.reference.vertices());
  ASSERT_EQ(reference.size(), 3u * n);
  // The tolerance's parts (argued below): the 0.01 mm rounding of the
  // displacements plus float rounding of a vertex at ~500 mm, per
  // coordinate; the float products' worst case, per term.
  const double unit_mm = 0.01;
  const double per_coordinate_mm = unit_mm / 2 + 3.1e-5;
  const double gemv = 2.0 * 3.0 * static_cast<double>(space->shape_vertices()) * std::ldexp(1.0, -24);
  double worst_ratio = 0, worst_diff = 0, worst_rounding = 0, worst_trained = 0;
  int trained_frames = 0;
  std::vector<double> worst_tolerance(static_cast<size_t>(k), 0);
  for (size_t f = 0; f < got.visemes.size(); ++f) {
    const proto::VisemeFrame& v = got.visemes[f];
    const proto::RegisteredFrame& r = got.registrations[f];
    ASSERT_EQ(v.frame_index(), r.frame_index());
    EXPECT_EQ(v.frame_index(), f);
    EXPECT_EQ(v.first_sequence(), r.first_sequence());
    EXPECT_EQ(v.time_ns(), r.time_ns());
    EXPECT_EQ(v.last_frame_arrival_ns(), r.last_frame_arrival_ns());
    EXPECT_EQ(v.publish_sequence(), f);
    EXPECT_GE(v.published_ns(), r.published_ns());
    EXPECT_EQ(v.shape_vertices(), space->shape_vertices());
    ASSERT_EQ(v.coordinates_size(), k);

    // The shape the registration message carries: reference vertex +
    // displacement where valid, NaN elsewhere.
    ASSERT_EQ(r.vertex_count(), n);
    ASSERT_DOUBLE_EQ(r.displacement_unit_mm(), unit_mm);
    const std::vector<int16_t> d = Array<int16_t>(r.displacement());
    ASSERT_EQ(d.size(), 3u * n);
    std::vector<float> shape(3 * n, std::numeric_limits<float>::quiet_NaN());
    for (uint32_t i = 0; i < n; ++i)
      if (r.vertex_valid()[i])
        for (int c = 0; c < 3; ++c)
          shape[3 * i + c] = static_cast<float>(reference[3 * i + c] + unit_mm * d[3 * i + c]);
    Eigen::VectorXf x;
    const int missing =
        model::ShapeVectorOf(*space, std::string(reinterpret_cast<const char*>(shape.data()), 4 * shape.size()),
                             r.vertex_valid(), &x);
    EXPECT_EQ(v.missing_vertices(), static_cast<uint32_t>(missing));
    const Eigen::VectorXf offline = model::Project(space->shape, x);
    const Eigen::VectorXd centred = (x - space->shape.mean).cast<double>();
    const Eigen::VectorXd exact = space->shape.dual.cast<double>() * centred;  // offline without float rounding
    // Live, the daemon projects the registration's float shape s; offline,
    // the message's r = reference + round((s - reference) / 0.01) * 0.01.
    // Where a vertex is not valid both take the mean; where it is, r - s
    // is the rounding e, |e| <= 0.005 mm, plus float rounding of
    // s - reference (< 2e-6 mm over 30 mm of motion), of r itself (half a
    // float ulp at 500 mm, 1.5e-5 mm) and of each side's x - mean
    // (1.5e-5 mm): |e| < 0.005031 mm. So live_j - offline_j =
    // sum_i dual_ji e_i plus the two float products' rounding:
    //  - for certain, |sum_i dual_ji e_i| <= 0.005031 sum_i |dual_ji|, and
    //    each product's rounding is at most (3m) 2^-24 sum_i |dual_ji
    //    (x - mean)_i|; this worst case holds always, but is loose (the
    //    rounding residues do not all line up);
    //  - e_i are the residues of rounding a smooth field at thousands of
    //    vertices to 0.01 mm: spread evenly over +-0.005 mm and unrelated
    //    to the basis, so sum_i dual_ji e_i has standard deviation
    //    sigma_j = 0.01 / sqrt(12) * |dual_j| (over the valid dimensions);
    //    and the float rounding is measured here as offline against the
    //    same product in double (the live product's is alike). Six sigma
    //    (a chance of 2e-9 per coordinate) plus four times that rounding.
    for (int j = 0; j < k; ++j) {
      double l1 = 0, l2 = 0, terms = 0;
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        if (!r.vertex_valid()[space->vertices[static_cast<size_t>(i / 3)]]) continue;
        const double w = static_cast<double>(space->shape.dual(j, i));
        l1 += std::abs(w);
        l2 += w * w;
        terms += std::abs(w * centred[i]);
      }
      const double certain = per_coordinate_mm * l1 + gemv * terms + 1e-6;
      const double rounding = std::abs(offline[j] - exact[j]);
      const double sigma = unit_mm / std::sqrt(12.0) * std::sqrt(l2);
      const double tolerance = 6 * sigma + 4 * rounding + 1e-6;
      const double diff = std::abs(static_cast<double>(v.coordinates(j)) - offline[j]);
      EXPECT_LE(diff, certain) << "3D frame " << f << " component " << j;
      EXPECT_LE(diff, tolerance) << "3D frame " << f << " component " << j << ": live " << v.coordinates(j)
                                 << ", offline " << offline[j] << " (sigma " << sigma << ", float rounding "
                                 << rounding << ")";
      worst_ratio = std::max(worst_ratio, diff / sigma);
      worst_diff = std::max(worst_diff, diff);
      worst_rounding = std::max(worst_rounding, rounding);
      worst_tolerance[static_cast<size_t>(j)] = std::max(worst_tolerance[static_cast<size_t>(j)], tolerance);
    }

    // The nearest cluster, on the coordinates as received.
    const Eigen::VectorXf a = Eigen::Map<const Eigen::VectorXf>(v.coordinates().data(), k);
    const model::NearestPhone nearest = model::NearestCluster(*space, a);
    ASSERT_GE(nearest.cluster, 0);
    EXPECT_EQ(v.nearest_phone(), space->clusters[static_cast<size_t>(nearest.cluster)].phone) << "3D frame " << f;
    EXPECT_EQ(v.nearest_viseme(), space->cluster_visemes[static_cast<size_t>(nearest.cluster)]) << "3D frame " << f;
    EXPECT_NEAR(v.distance(), nearest.distance, 1e-9 * (1 + nearest.distance)) << "3D frame " << f;

    // The trainer registered this very session to the same reference with
    // the same policy, offline (`articula register`'s, which lossless live
    // registration equals message for message), and projected each frame in
    // speech from its full float shape: the live coordinates are those.
    for (const model::SpaceFrame& t : space->frames) {
      if (t.session != 0 || t.frame_index != v.frame_index()) continue;
      ++trained_frames;
      for (int j = 0; j < k; ++j) {
        const double diff = std::abs(static_cast<double>(v.coordinates(j)) - t.coordinates[j]);
        worst_trained = std::max(worst_trained, diff);
        EXPECT_LE(diff, 1e-5 * (1 + std::abs(t.coordinates[j]))) << "3D frame " << f << " component " << j;
      }
    }
  }
  EXPECT_GE(trained_frames, 30) << "training frames of the session found among the live ones";
  // The tolerance constrains: a small part of each coordinate's spread
  // over the training frames.
  for (int j = 0; j < k; ++j)
    EXPECT_LT(worst_tolerance[static_cast<size_t>(j)], 0.01 * std::sqrt(space->shape.variance[j]))
        << "component " << j;
  std::fprintf(stderr, "viseme: live against offline, worst difference %.3g (%.2f sigma of the rounding), float "
               "rounding at most %.3g; tolerance at most %.3g, component 0's sd %.3g\n",
               worst_diff, worst_ratio, worst_rounding,
               *std::max_element(worst_tolerance.begin(), worst_tolerance.end()),
               std::sqrt(space->shape.variance[0]));
  std::fprintf(stderr, "viseme: live against the trainer's coordinates of the same %d frames: worst difference %.3g\n",
               trained_frames, worst_trained);

  // The control socket's schemas describe the message.
  google::protobuf::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(got.schemas));
  bool listed = false;
  for (const auto& file : set.file())
    for (const auto& message : file.message_type())
      if (file.name() == "articula/stream.proto" && message.name() == "VisemeFrame") listed = message.field_size() >= 11;
  EXPECT_TRUE(listed) << "VisemeFrame not in the schemas' articula/stream.proto";
}

TEST(DaemonViseme, BadVisemeConfigIsRefusedWithOneErrorNamingTheField) {
  TempDir dir("_viseme_config");
  const fs::path log = dir.path / "log.txt";
  const std::string session = Session(), space = Space();
  const std::vector<std::string> replay = {"--source", "replay", "--replay", session, "--check-config"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), replay.begin(), replay.end());
    return extra;
  };
  // One error, the last line, naming the field.
  auto refused = [&](const std::string& expected) {
    const std::string text = Read(log);
    EXPECT_NE(text.find(expected), std::string::npos) << text;
    EXPECT_EQ(text.find("config is valid"), std::string::npos) << text;
    // The error is one line; other lines (the reference's) do not mention the space.
    size_t lines_with_space = 0, start = 0;
    while (start < text.size()) {
      const size_t end = text.find('\n', start);
      const std::string line = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
      lines_with_space += line.find("viseme_space") != std::string::npos ? 1 : 0;
      if (end == std::string::npos) break;
      start = end + 1;
    }
    EXPECT_EQ(lines_with_space, 1u) << text;
  };
  const std::vector<std::string> at_half = {"--registration-reference", session, "--registration-cell", "0.5"};
  auto registered = [&](std::vector<std::string> extra, const std::vector<std::string>& registration) {
    extra.insert(extra.begin(), registration.begin(), registration.end());
    return with(extra);
  };

  // The space's own reference: valid, and the log says what was loaded.
  EXPECT_EQ(RunDaemon(registered({"--viseme-space", space}, at_half), log), 0) << Read(log);
  EXPECT_NE(Read(log).find("viseme: space " + space + ": 10 components, "), std::string::npos) << Read(log);

  // The daemon's default 1 mm grid: the same vertex cells, the surface
  // sampled on another grid (vertices under 2e-4 mm apart): the same face.
  EXPECT_EQ(RunDaemon(with({"--registration-reference", session, "--viseme-space", space}), log), 0) << Read(log);
  EXPECT_NE(Read(log).find("viseme: space " + space + ": 10 components, "), std::string::npos) << Read(log);

  // Another frame of the session: the face moved, another reference.
  std::vector<std::string> frame_5 = at_half;
  frame_5.insert(frame_5.end(), {"--registration-frame", "5"});
  EXPECT_EQ(RunDaemon(registered({"--viseme-space", space}, frame_5), log), 2) << Read(log);
  refused("the daemon's (registration_reference, registration_frame, registration_cell_mm) " + session +
          " 3D frame 5 (");
  // (20204 vertices against 20405 on the test session; the same count would
  // name the vertex farthest apart instead.)
  EXPECT_TRUE(Read(log).find(" vertices against ") != std::string::npos ||
              Read(log).find(" mm apart (at most 0.01 mm allowed)") != std::string::npos)
      << Read(log);

  // No live registration.
  EXPECT_EQ(RunDaemon(with({"--viseme-space", space}), log), 2) << Read(log);
  refused("config: viseme_space '" + space + "': expected live registration on too (registration_reference set)");

  // No such file; a file that is not a space (garbage, and a session).
  const std::string missing = (dir.path / "missing.mcap").string();
  EXPECT_EQ(RunDaemon(registered({"--viseme-space", missing}, at_half), log), 2) << Read(log);
  refused("config: viseme_space '" + missing + "': expected an existing viseme space file");
  const std::string garbage = (dir.path / "garbage.mcap").string();
  {
    std::ofstream(garbage) << "not a viseme space";
  }
  EXPECT_EQ(RunDaemon(registered({"--viseme-space", garbage}, at_half), log), 2) << Read(log);
  refused("viseme_space: " + garbage + ": ");
  EXPECT_EQ(RunDaemon(registered({"--viseme-space", session}, at_half), log), 2) << Read(log);
  refused("viseme_space: " + session + ": not a viseme space");
  // A space cut short: its first half.
  const std::string cut = (dir.path / "cut.mcap").string();
  {
    const std::string bytes = Read(space);
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  EXPECT_EQ(RunDaemon(registered({"--viseme-space", cut}, at_half), log), 2) << Read(log);
  refused("viseme_space: " + cut + ": ");
}

}  // namespace
}  // namespace articula::daemon
