// articulad's live registration stage, end to end: the Daemon in-process
// with its real sockets (ZeroMQ over ipc), replaying one second of the
// virtual rig's talking head (`articula simulate`) at its recorded 200 Hz,
// with that session's 3D frame 0 as the reference:
//  - a subscriber to "registration" gets the reference mesh first, then
//    registered frames in order, whose poses are proper rotations near the
//    head's sway and whose displacements decode to the face's non-rigid
//    motion (within the lips' ~20 mm range) on nearly every vertex;
//  - the status accounts for every 3D frame out: registered, dropped behind
//    or failed;
//  - bad registration config is refused at start, naming the field (exit 2).
#include <sys/file.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <zmq.h>

#include "articula/registration.pb.h"
#include "clients/stream/depth_stream.h"
#include "daemon/daemon.h"
#include "pipeline/reconstruct/session_depth.h"
#include "pipeline/register/registration_proto.h"
#include "pipeline/register/sequence_registrar.h"
#include "tests/daemon/daemon_process.h"

namespace articula::daemon {
namespace {

namespace fs = std::filesystem;
using testing::Read;
using testing::RunDaemon;
using TempDir = testing::ScratchDir;

const std::string& Session() { return testing::HelloSession(); }

template <typename T>
std::vector<T> Array(const std::string& bytes) {
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

struct Received {
  bool reference_first = false;
  proto::RegistrationReference reference;
  std::vector<proto::RegisteredFrame> frames;
  uint64_t sequence_gaps = 0;
  proto::DaemonStatus status;
};

Received RunWithRegistration(const fs::path& dir, bool lossless = false) {
  Received got;
  Config c;
  c.source = "replay";
  c.replay_path = Session();
  // Live, at a quarter of the recorded rate (50 camera frames/s, 10 3D
  // frames/s): ctest runs other tests beside this one on the same 2 cores,
  // and at the full rate the machine's load, not the daemon, decided how
  // many frames decode and registration kept (once 35 of 40 out, 4
  // registered). The full-rate figure is the daemon benchmark's
  // (docs/PERFORMANCE.md).
  c.replay_rate = 0.25;
  c.lossless = lossless;  // every 3D frame registered, in order, as fast as it goes
  c.publish_mesh = true;
  c.publish_endpoint = "ipc://" + (dir / "pub").string();
  c.control_endpoint = "ipc://" + (dir / "ctl").string();
  c.publish_hwm = 100000;  // nothing lost on the way to this subscriber
  c.wait_subscribers = 1;  // ours, to "registration"
  c.registration_reference = Session();
  c.registration_frame = 0;
  auto d = Daemon::Create(c);
  EXPECT_TRUE(d) << d.message();
  if (!d) return got;
  void* ctx = zmq_ctx_new();
  void* sub = zmq_socket(ctx, ZMQ_SUB);
  zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "registration", 12);
  zmq_connect(sub, c.publish_endpoint.c_str());
  (*d)->Start();
  std::atomic<bool> stop{false};
  std::thread main_loop([&] {
    while (!stop.load() && !(*d)->finished()) (*d)->Tick(5);
  });
  uint64_t last = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < until) {
    // Finished first, then a last quiet 200 ms: everything sent has arrived.
    const bool finished = (*d)->finished();
    const auto parts = stream::ReceiveMessage(sub, 200);
    if (parts.empty()) {
      if (finished) break;
      continue;
    }
    EXPECT_EQ(parts.size(), 2u);
    if (parts.size() != 2) continue;
    if (parts[0] == "registration_reference") {
      got.reference_first = got.frames.empty() && got.reference.vertex_count() == 0;
      EXPECT_TRUE(got.reference.ParseFromString(parts[1]));
      continue;
    }
    EXPECT_EQ(parts[0], "registration");
    proto::RegisteredFrame f;
    EXPECT_TRUE(f.ParseFromString(parts[1]));
    if (!got.frames.empty() && f.publish_sequence() != last + 1) ++got.sequence_gaps;
    last = f.publish_sequence();
    got.frames.push_back(std::move(f));
  }
  stop = true;
  main_loop.join();
  const Status end = (*d)->Shutdown();
  EXPECT_NE(end.message().find("end of"), std::string::npos) << end.message();
  got.status = (*d)->Report();  // after the stop: nothing in flight
  const int linger = 0;
  zmq_setsockopt(sub, ZMQ_LINGER, &linger, sizeof linger);
  zmq_close(sub);
  zmq_ctx_term(ctx);
  return got;
}

TEST(DaemonRegistration, PublishesPosesAndDisplacementsForEveryFrameItKeepsUp) {
  TempDir dir("_registration");
  const auto t0 = std::chrono::steady_clock::now();
  const Received got = RunWithRegistration(dir.path);
  const proto::DaemonStatus& s = got.status;
  std::fprintf(stderr, "registration: %llu 3D frames out, %llu registered, %llu dropped behind, %llu failed (%s), "
               "%llu reacquired; latency p50 %.1f ms p99 %.1f ms; compute p50 %.1f ms p99 %.1f ms; %.1f s\n",
               static_cast<unsigned long long>(s.frames_out()), static_cast<unsigned long long>(s.registered()),
               static_cast<unsigned long long>(s.registration_dropped_behind()),
               static_cast<unsigned long long>(s.registration_failed()), s.registration_error().c_str(),
               static_cast<unsigned long long>(s.registration_reacquired()), s.registration_latency_p50_ms(),
               s.registration_latency_p99_ms(), s.registration_compute_p50_ms(), s.registration_compute_p99_ms(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());

  // The reference mesh, before any frame.
  EXPECT_TRUE(got.reference_first);
  const uint32_t n = got.reference.vertex_count();
  ASSERT_GT(n, 1000u);
  EXPECT_EQ(got.reference.vertices().size(), 12u * n);
  EXPECT_EQ(got.reference.frame_index(), 0u);
  EXPECT_GT(got.reference.faces().size(), 0u);

  // Every 3D frame out is accounted for, and every registered one arrived.
  EXPECT_TRUE(s.registration());
  EXPECT_GE(s.frames_out(), 38u);  // 40 in the session; decode may skip one at the start
  EXPECT_EQ(s.registered() + s.registration_dropped_behind() + s.registration_failed(), s.frames_out());
  EXPECT_EQ(s.registration_in_stage(), 0u);
  EXPECT_EQ(s.registration_published(), s.registered());
  EXPECT_EQ(got.frames.size(), s.registered());
  EXPECT_EQ(got.sequence_gaps, 0u);
  // At 10 Hz registration (15-45 ms a frame, at a lower priority than the
  // depth pipeline) keeps most frames, fewer while other tests load the
  // machine; enough here to check the values on. None fail on the clean
  // rig.
  EXPECT_GE(s.registered(), 8u) << s.registration_error();
  EXPECT_EQ(s.registration_failed(), 0u) << s.registration_error();
  EXPECT_GT(s.registration_latency_p50_ms(), 0);

  uint64_t last_index = 0;
  double worst_rotation_deg = 0, worst_valid = 1, worst_p99_mm = 0;
  for (size_t k = 0; k < got.frames.size(); ++k) {
    const proto::RegisteredFrame& f = got.frames[k];
    if (k > 0) {
      EXPECT_GT(f.frame_index(), last_index);
    }
    last_index = f.frame_index();
    EXPECT_GE(f.published_ns(), f.last_frame_arrival_ns());
    EXPECT_LT(f.published_ns() - f.last_frame_arrival_ns(), 2'000'000'000);
    // A proper rotation: orthonormal with determinant +1 (to rounding).
    ASSERT_EQ(f.rotation_size(), 9);
    ASSERT_EQ(f.translation_size(), 3);
    Eigen::Matrix3d r;
    for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = f.rotation(i);
    EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-6);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-6);
    // The sim's head sways by a few degrees and millimetres about frame 0.
    const double angle_deg = std::acos(std::clamp((r.trace() - 1) / 2, -1.0, 1.0)) * 180 / M_PI;
    worst_rotation_deg = std::max(worst_rotation_deg, angle_deg);
    EXPECT_LT(std::hypot(f.translation(0), f.translation(1), f.translation(2)), 100.0);
    // Compact displacements: int16 x, y, z per vertex in 0.01 mm.
    ASSERT_EQ(f.vertex_count(), n);
    EXPECT_TRUE(f.shape().empty());
    EXPECT_DOUBLE_EQ(f.displacement_unit_mm(), 0.01);
    const std::vector<int16_t> d = Array<int16_t>(f.displacement());
    const std::vector<uint8_t> valid = Array<uint8_t>(f.vertex_valid());
    ASSERT_EQ(d.size(), 3u * n);
    ASSERT_EQ(valid.size(), n);
    std::vector<double> moved_mm;
    uint32_t valid_count = 0;
    for (uint32_t i = 0; i < n; ++i) {
      if (!valid[i]) {
        EXPECT_EQ(d[3 * i], 32767);
        continue;
      }
      ++valid_count;
      moved_mm.push_back(0.01 * std::hypot(d[3 * i], d[3 * i + 1], d[3 * i + 2]));
    }
    EXPECT_EQ(valid_count, f.valid_vertices());
    const double valid_share = static_cast<double>(valid_count) / n;
    worst_valid = std::min(worst_valid, valid_share);
    EXPECT_GT(valid_share, 0.9) << "3D frame " << f.frame_index();
    if (moved_mm.empty()) continue;
    std::sort(moved_mm.begin(), moved_mm.end());
    // The face moves non-rigidly by at most the lips' ~20 mm (the jaw
    // opening); the head's rigid sway is in the pose, not here.
    const double p99 = moved_mm[moved_mm.size() * 99 / 100];
    worst_p99_mm = std::max(worst_p99_mm, p99);
    EXPECT_LT(p99, 20.0) << "3D frame " << f.frame_index();
    EXPECT_LT(moved_mm[moved_mm.size() / 2], 2.0) << "3D frame " << f.frame_index();  // most of the face is still
  }
  EXPECT_LT(worst_rotation_deg, 15.0);
  std::fprintf(stderr, "registration: worst rotation from the reference %.2f deg, worst valid share %.3f, worst "
               "p99 displacement %.2f mm over %zu frames\n",
               worst_rotation_deg, worst_valid, worst_p99_mm, got.frames.size());
}

TEST(DaemonRegistration, BadRegistrationConfigIsRefusedNamingTheField) {
  TempDir dir("_registration_config");
  const fs::path log = dir.path / "log.txt";
  const std::string session = Session();
  const std::vector<std::string> replay = {"--source", "replay", "--replay", session, "--check-config"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), replay.begin(), replay.end());
    return extra;
  };
  EXPECT_EQ(RunDaemon(with({"--registration-reference", (dir.path / "missing.mcap").string()}), log), 2);
  EXPECT_NE(Read(log).find("registration_reference '" + (dir.path / "missing.mcap").string() +
                           "': expected an existing session file"),
            std::string::npos)
      << Read(log);
  EXPECT_EQ(RunDaemon(with({"--registration-reference", session, "--registration-frame", "-1"}), log), 2);
  EXPECT_NE(Read(log).find("registration_frame: expected a 3D frame index >= 0"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon(with({"--registration-reference", session, "--registration-frame", "999"}), log), 2);
  EXPECT_NE(Read(log).find("registration_frame: " + session + " has 40 3D frames (0..39), not frame 999"),
            std::string::npos)
      << Read(log);
  EXPECT_EQ(RunDaemon(with({"--registration-reference", session, "--registration-cell", "5"}), log), 2);
  EXPECT_NE(Read(log).find("registration_cell_mm: expected a grid cell of 0.25 to 2 mm"), std::string::npos)
      << Read(log);
  {
    std::ofstream(dir.path / "not_a_session.mcap") << "hello";
  }
  EXPECT_EQ(RunDaemon(with({"--registration-reference", (dir.path / "not_a_session.mcap").string()}), log), 2);
  EXPECT_NE(Read(log).find("registration_reference: " + (dir.path / "not_a_session.mcap").string()), std::string::npos)
      << Read(log);
  // The session's own frame 0: valid, and the log names the reference.
  EXPECT_EQ(RunDaemon(with({"--registration-reference", session, "--registration-frame", "0"}), log), 0) << Read(log);
  EXPECT_NE(Read(log).find("registration: reference " + session + " 3D frame 0: "), std::string::npos) << Read(log);
}

TEST(DaemonRegistration, LosslessLiveRegistrationIsTheOfflineOne) {
  // Live: lossless replay, so every 3D frame is registered, in order.
  TempDir dir("_registration_lossless");
  const Received got = RunWithRegistration(dir.path, /*lossless=*/true);
  ASSERT_EQ(got.status.registration_dropped_behind(), 0u);
  ASSERT_EQ(got.frames.size(), 40u) << got.status.registration_error();

  // Offline: the same frames of the same session through the same policy
  // (reg::SequenceRegistrar) with the daemon's default 1 mm grid.
  const reg::RegistrationOptions options = reg::RegistrationOptionsForCell(1.0);
  auto rig = reconstruct::ReadRig(Session());
  ASSERT_TRUE(rig) << rig.message();
  auto ref_depth = reconstruct::ReadDepthFrame(Session(), *rig, Triangulator::Options(), 0);
  ASSERT_TRUE(ref_depth) << ref_depth.message();
  auto reference = reg::MakeReference(*ref_depth, rig->calibration.camera_matrix, options);
  ASSERT_TRUE(reference) << reference.message();
  reg::SequenceRegistrar registrar(*reference, options);
  std::vector<proto::RegisteredFrame> offline;
  reg::FrameRegistration r;
  auto stats = reconstruct::ForEachDepthField(Session(), *rig, Triangulator::Options(), nullptr,
                                              [&](const reconstruct::DepthFrame& f, bool*) {
                                                const Status s = registrar.Register(*f.depth, &r);
                                                EXPECT_TRUE(s) << s.message();
                                                if (s) offline.push_back(reg::FrameToProto(*reference, r, 0, f.id, true));
                                                return Status::Ok();
                                              });
  ASSERT_TRUE(stats) << stats.message();
  ASSERT_EQ(offline.size(), got.frames.size());
  for (size_t k = 0; k < offline.size(); ++k) {
    proto::RegisteredFrame live = got.frames[k];
    // What only the live stream has: when it was sent and its place on the topic.
    live.clear_published_ns();
    live.clear_publish_sequence();
    live.clear_last_frame_arrival_ns();
    EXPECT_EQ(live.frame_index(), offline[k].frame_index());
    EXPECT_TRUE(live.SerializeAsString() == offline[k].SerializeAsString())
        << "3D frame " << offline[k].frame_index() << ": live and offline registrations differ";
  }
  // 3D frame 0 is the reference (registration_frame 0): registered live,
  // it is the identity, every vertex valid and not displaced, every marker found.
  const proto::RegisteredFrame& f = got.frames[0];
  ASSERT_EQ(f.frame_index(), 0u);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(f.rotation(i), i % 4 == 0 ? 1.0 : 0.0, 1e-9) << i;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(f.translation(i), 0.0, 1e-6) << i;
  EXPECT_EQ(f.valid_vertices(), f.vertex_count());
  EXPECT_EQ(f.markers_lost(), 0u);
  for (const int16_t d : Array<int16_t>(f.displacement())) ASSERT_EQ(d, 0);
}

}  // namespace
}  // namespace articula::daemon
