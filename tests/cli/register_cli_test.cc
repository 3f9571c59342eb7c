// `articula register`: a recorded virtual-rig session registered to its
// first 3D frame, written as the documented channels with pictures; and the
// bad inputs it must refuse (no markers in view, a reference frame out of
// range, a session of another rig), each one clear error, no output left.
#include <cmath>
#include <map>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "articula/registration.pb.h"
#include "pipeline/io/mcap_reader.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/pattern_renderer.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"
#include "tests/support/virtual_rig.h"

namespace articula {
namespace {

namespace fs = std::filesystem;
using ::articula::testing::RunCli;

// `groups` 3D frames of the speaking head; `focal_delta` changes the
// recorded camera matrix (another rig).
void WriteHeadSession(const fs::path& path, int groups, double focal_delta = 0) {
  testing::VirtualRig rig(true, sim::HeadMotionOptions(), 11);
  ASSERT_TRUE(rig.ok());
  io::RigDescription desc;
  desc.rig_id = "virtual-rig";
  desc.calibration = rig.sim().calibration();
  desc.calibration.camera_matrix(0, 0) += focal_delta;
  desc.codec = rig.sim().codec();
  auto w = io::SessionWriter::Create(path.string(), desc);
  ASSERT_TRUE(w) << w.message();
  const int n = rig.sim().pattern_count();
  for (int i = 0; i < groups * n; ++i) {
    CameraFrame f;
    rig.sim().RenderFrame(static_cast<uint64_t>(i), &f);
    ASSERT_TRUE((*w)->WriteFrame(f));
  }
  ASSERT_TRUE((*w)->Close());
}

// A sphere: surface, but no markers.
void WriteSphereSession(const fs::path& path) {
  io::RigDescription rig;
  rig.rig_id = "virtual-rig";
  testing::VirtualRig head(false, sim::HeadMotionOptions(), 1);
  rig.calibration = head.sim().calibration();
  rig.codec = head.sim().codec();
  rig.codec.projector_size = rig.calibration.projector_size;
  auto codec = codec::CreateCodec(rig.codec);
  ASSERT_TRUE(codec);
  const auto patterns = (*codec)->GeneratePatterns();
  auto w = io::SessionWriter::Create(path.string(), rig);
  ASSERT_TRUE(w) << w.message();
  const auto group = sim::RenderPatterns(sim::SphereScene(), rig.calibration, patterns, sim::RenderOptions());
  for (int g = 0; g < 2; ++g)
    for (int k = 0; k < static_cast<int>(patterns.size()); ++k) {
      CameraFrame f;
      f.image = group.frames[static_cast<size_t>(k)];
      f.sequence = static_cast<uint64_t>(g * static_cast<int>(patterns.size()) + k);
      f.sensor_time_ns = static_cast<int64_t>(f.sequence) * 5000000;
      f.pattern_index = k;
      ASSERT_TRUE((*w)->WriteFrame(f));
    }
  ASSERT_TRUE((*w)->Close());
}

struct Registered {
  std::map<std::string, int> counts;
  std::vector<std::pair<std::string, uint64_t>> log_times;  // topic and log time, in file order
  proto::RegistrationReference reference;
  std::vector<proto::RegisteredFrame> frames;
  proto::RegistrationCrop crop;
};

class Collect final : public io::mcap::Visitor {
 public:
  explicit Collect(Registered* r) : r_(r) {}
  void OnChannel(const io::mcap::Channel& c) override { topics_[c.id] = c.topic; }
  void OnMessage(const io::mcap::Message& m) override {
    const std::string& topic = topics_[m.channel_id];
    ++r_->counts[topic];
    r_->log_times.emplace_back(topic, m.log_time);
    const std::string data(m.data);
    if (topic == "/registration/reference") {
      EXPECT_TRUE(r_->reference.ParseFromString(data));
    } else if (topic == "/registration/crop") {
      EXPECT_TRUE(r_->crop.ParseFromString(data));
    } else if (topic == "/registration/frame") {
      EXPECT_TRUE(r_->frames.emplace_back().ParseFromString(data));
    }
  }

 private:
  Registered* r_;
  std::map<uint16_t, std::string> topics_;
};

TEST(RegisterCli, WritesTheRegisteredSequenceAndPictures) {
  const fs::path dir = testing::TempDir("register_cli_ok");
  const fs::path session = dir / "take.mcap", out = dir / "reg.mcap", preview = dir / "preview";
  WriteHeadSession(session, 6);
  const auto run = RunCli("register " + session.string() + " -o " + out.string() + " --preview " + preview.string() +
                              " --preview-every 4",
                          dir);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("6 of 6 3D frames registered"), std::string::npos) << run.out;
  EXPECT_NE(run.err.find("reference"), std::string::npos) << run.err;  // the progress names the reference

  Registered r;
  Collect visitor(&r);
  auto read = io::mcap::ReadFile(out.string(), &visitor);
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(r.counts["/registration/reference"], 1);
  EXPECT_EQ(r.counts["/registration/frame"], 6);
  EXPECT_EQ(r.counts["/registration/crop"], 1);
  const uint32_t n = r.reference.vertex_count();
  ASSERT_GT(n, 10000u);  // a face of ~140 x 200 mm at a vertex per mm, less the crop's sides
  EXPECT_EQ(r.reference.vertices().size(), 12u * n);
  EXPECT_EQ(r.reference.vertex_cells().size(), 4u * n);
  EXPECT_GT(r.reference.markers_size(), 20);
  for (size_t k = 0; k < r.frames.size(); ++k) {
    const auto& f = r.frames[k];
    EXPECT_EQ(f.frame_index(), k);
    ASSERT_EQ(f.shape().size(), 12u * n);
    ASSERT_EQ(f.vertex_valid().size(), n);
    ASSERT_EQ(f.flow().size(), 8u * n);
    ASSERT_EQ(f.rotation_size(), 9);
    // A proper rotation: the head turns by at most a few degrees.
    Eigen::Matrix3d rot;
    for (int i = 0; i < 9; ++i) rot(i / 3, i % 3) = f.rotation(i);
    EXPECT_NEAR(rot.determinant(), 1.0, 1e-9);
    EXPECT_GT(rot.trace(), 1 + 2 * std::cos(5 * M_PI / 180));
    EXPECT_GT(f.valid_vertices(), 0.9 * n);
    // Every placed vertex lies within the lips' reach (25 mm) of where the
    // reference has it.
    const auto* shape = reinterpret_cast<const float*>(f.shape().data());
    const auto* ref = reinterpret_cast<const float*>(r.reference.vertices().data());
    double worst = 0;
    for (uint32_t i = 0; i < n; ++i)
      if (f.vertex_valid()[i])
        worst = std::max(worst, std::hypot(double{shape[3 * i] - ref[3 * i]}, double{shape[3 * i + 1] - ref[3 * i + 1]},
                                           double{shape[3 * i + 2] - ref[3 * i + 2]}));
    EXPECT_LT(worst, 25.0) << "frame " << k;
  }
  // Frame 0 is the reference (the default): it registers to itself exactly
  // (tests/register/reference_self_test.cc), through the file too.
  {
    const auto& f = r.frames[0];
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(f.rotation(i), i % 4 == 0 ? 1.0 : 0.0, 1e-9) << i;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(f.translation(i), 0.0, 1e-6) << i;
    EXPECT_EQ(f.valid_vertices(), n);
    EXPECT_EQ(f.shape(), r.reference.vertices());
    EXPECT_EQ(f.texture(), r.reference.grey());
    EXPECT_EQ(f.markers_lost(), 0u);
    const auto* flow = reinterpret_cast<const float*>(f.flow().data());
    for (uint32_t i = 0; i < 2 * n; ++i) ASSERT_EQ(flow[i], 0.0f) << i;
  }
  EXPECT_EQ(r.crop.vertex_in_crop().size(), n);
  EXPECT_GT(r.crop.vertices_in_crop(), 0.6 * n);
  EXPECT_LE(r.crop.vertices_in_crop(), n);
  for (const char* name : {"s0_f000000.png", "s0_f000004.png", "flow_s0_f000000.png", "markers.png", "crop.png"})
    EXPECT_TRUE(fs::is_regular_file(preview / name)) << name;
}

TEST(RegisterCli, SessionsPlayOneAfterTheOtherByLogTime) {
  // Two sessions (the same take twice): a reader that plays by log time
  // (Foxglove) must see the reference, session 0, session 1, then the crop,
  // as the file holds them.
  const fs::path dir = testing::TempDir("register_cli_log_time");
  const fs::path session = dir / "take.mcap", out = dir / "reg.mcap";
  WriteHeadSession(session, 3);
  const auto run = RunCli("register " + session.string() + " " + session.string() + " -o " + out.string(), dir);
  ASSERT_EQ(run.code, 0) << run.err;
  Registered r;
  Collect visitor(&r);
  ASSERT_TRUE(io::mcap::ReadFile(out.string(), &visitor));
  ASSERT_EQ(r.log_times.size(), 1u + 6u + 1u);
  EXPECT_EQ(r.log_times.front().first, "/registration/reference");
  EXPECT_EQ(r.log_times.back().first, "/registration/crop");
  for (size_t k = 1; k < r.log_times.size(); ++k)
    EXPECT_LT(r.log_times[k - 1].second, r.log_times[k].second) << "message " << k << " plays before message " << k - 1;
  ASSERT_EQ(r.frames.size(), 6u);
  for (size_t k = 0; k < 6; ++k) EXPECT_EQ(r.frames[k].session_index(), k / 3);
  // Each session keeps its own camera times and 3D frame indices.
  EXPECT_EQ(r.frames[0].time_ns(), r.frames[3].time_ns());
  EXPECT_EQ(r.frames[0].frame_index(), r.frames[3].frame_index());
  EXPECT_EQ(r.frames[4].first_sequence(), 5u);
}

TEST(RegisterCli, BadInputIsOneClearErrorAndNoOutput) {
  const fs::path dir = testing::TempDir("register_cli_bad");
  const fs::path take = dir / "take.mcap", other = dir / "other_rig.mcap", sphere = dir / "sphere.mcap";
  const fs::path out = dir / "reg.mcap";
  WriteHeadSession(take, 2);
  WriteHeadSession(other, 2, 25.0);
  WriteSphereSession(sphere);
  struct Case {
    std::string args, expected;
  };
  const Case cases[] = {
      {take.string() + " --reference " + take.string() + ":7", "has 2 3D frames (0..1), not frame 7"},
      {take.string() + " --reference " + take.string() + ":x", "--reference"},
      {take.string() + " " + other.string(), "another rig"},
      {sphere.string(), "markers"},
      {(dir / "missing.mcap").string(), "missing.mcap"},
  };
  for (const auto& c : cases) {
    const auto run = RunCli("register " + c.args + " -o " + out.string(), dir);
    EXPECT_EQ(run.code, 2) << c.args << "\n" << run.err;
    EXPECT_NE(run.err.find(c.expected), std::string::npos) << c.args << "\n" << run.err;
    EXPECT_FALSE(fs::exists(out)) << c.args;
    int error_lines = 0;
    for (size_t p = run.err.find("error:"); p != std::string::npos; p = run.err.find("error:", p + 1)) ++error_lines;
    EXPECT_EQ(error_lines, 1) << run.err;
  }
  const auto run = RunCli("register " + take.string() + " -o " + (dir / "reg.txt").string(), dir);
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("expected a .mcap file"), std::string::npos) << run.err;
  // Nothing but the inputs is left in the directory.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().extension(), ".mcap") << e.path();
}

}  // namespace
}  // namespace articula
