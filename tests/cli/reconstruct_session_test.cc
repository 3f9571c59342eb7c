// `articula reconstruct SESSION -o DIR`: every complete 3D frame to files
// named by index, dropped groups skipped and counted, accuracy kept.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/io/pcd.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/pattern_renderer.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

namespace fs = std::filesystem;
using ::articula::testing::RunCli;

// Four ps3+2 groups of the sphere scene (fresh noise each), frame 12 lost.
sim::GroundTruth WriteSession(const std::string& path) {
  io::RigDescription rig;
  rig.rig_id = "sim";
  rig.calibration = sim::DefaultRigCalibration();
  rig.codec.name = "ps3+2";
  rig.codec.projector_size = rig.calibration.projector_size;
  auto codec = codec::CreateCodec(rig.codec);
  const auto patterns = (*codec)->GeneratePatterns();
  auto w = io::SessionWriter::Create(path, rig);
  EXPECT_TRUE(w) << w.message();
  sim::GroundTruth truth;
  for (int g = 0; g < 4; ++g) {
    sim::RenderOptions o;
    o.seed = 10 + g;
    const auto group = sim::RenderPatterns(sim::SphereScene(), rig.calibration, patterns, o);
    truth = group.truth;
    for (int k = 0; k < 5; ++k) {
      const uint64_t seq = 5 * g + k;
      if (seq == 12) continue;
      CameraFrame f;
      f.image = group.frames[k];
      f.sequence = seq;
      f.sensor_time_ns = static_cast<int64_t>(seq) * 5000000;
      f.pattern_index = k;
      EXPECT_TRUE((*w)->WriteFrame(f));
    }
  }
  EXPECT_TRUE((*w)->Close());
  return truth;
}

TEST(ReconstructSession, EveryCompleteGroupByIndex) {
  const fs::path dir = ::articula::testing::TempDir("recon_session");
  const std::string session = (dir / "s.mcap").string();
  const sim::GroundTruth truth = WriteSession(session);
  const fs::path out = dir / "out";
  const auto r = RunCli("reconstruct " + session + " -o " + out.string() + " --format pcd,png", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("3 3D frames reconstructed of 3 complete groups (1 dropped)"), std::string::npos) << r.out;
  for (const char* name : {"000000.pcd", "000001.pcd", "000003.pcd", "000000.png", "000003.png", "summary.json"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  EXPECT_FALSE(fs::exists(out / "000002.pcd"));
  EXPECT_FALSE(fs::exists(out / "000000.ply"));
  const std::string summary = ::articula::testing::Slurp(out / "summary.json");
  for (const char* expected : {"\"frames\": 19", "\"groups\": 3", "\"groups_dropped\": 1", "\"frames_dropped\": 4",
                               "\"sequence_gaps\": 1", "\"reconstructed\": 3", "\"codec\": \"ps3+2\""})
    EXPECT_NE(summary.find(expected), std::string::npos) << expected << " in " << summary;

  // The last 3D frame is as accurate as a single reconstructed group: the
  // sphere scene's predicted RMS is 0.28 mm (tests/triangulate/roundtrip_test.cc).
  auto cloud = io::ReadPcd((out / "000003.pcd").string());
  ASSERT_TRUE(cloud) << cloud.message();
  double sum2 = 0;
  int n = 0;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const cv::Vec3f p = cloud->points_mm(y, x);
      if (std::isnan(p[2]) || truth.edge(y, x) || !truth.lit(y, x)) continue;
      const double e = cv::norm(cv::Vec3d(p) - cv::Vec3d(truth.points_mm(y, x)));
      sum2 += e * e;
      ++n;
    }
  ASSERT_GT(n, 150000);
  EXPECT_LT(std::sqrt(sum2 / n), 1.25 * 0.28);

  const auto every = RunCli("reconstruct " + session + " -o " + (dir / "every").string() + " --every 3 --format pcd", dir);
  ASSERT_EQ(every.code, 0) << every.err;
  EXPECT_TRUE(fs::exists(dir / "every" / "000000.pcd"));
  EXPECT_TRUE(fs::exists(dir / "every" / "000003.pcd"));
  EXPECT_FALSE(fs::exists(dir / "every" / "000001.pcd"));
}

TEST(ReconstructSession, BadSessionsExitWithCode2) {
  const fs::path dir = ::articula::testing::TempDir("recon_session_bad");
  {
    io::RigDescription rig;
    rig.calibration = sim::DefaultRigCalibration();
    auto w = io::SessionWriter::Create((dir / "empty.mcap").string(), rig);
    ASSERT_TRUE(w);
    ASSERT_TRUE((*w)->Close());
  }
  auto r = RunCli("reconstruct " + (dir / "empty.mcap").string() + " -o " + (dir / "o1").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("session has no camera frames"), std::string::npos) << r.err;
  std::ofstream(dir / "text.mcap") << "plain text";
  r = RunCli("reconstruct " + (dir / "text.mcap").string() + " -o " + (dir / "o2").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not an MCAP file"), std::string::npos) << r.err;
  r = RunCli("reconstruct " + (dir / "text.mcap").string() + " -o " + (dir / "o3").string() + " --format obj", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown format 'obj'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace articula
