// Depth encoding: a virtual-rig depth field survives the wire form within
// half the quantisation unit in depth, its texture exactly, and at 40 Hz the
// depth stays under the 10 MB/s the daemon's depth topic may use.
#include "pipeline/io/depth_encoding.h"

#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::io {
namespace {

// One reconstructed 3D frame of the talking-head rig.
struct Reconstructed {
  DepthField depth;
  DepthEncoding encoding;
  Reconstructed() {
    const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 1);
    auto rig = sim::RigSimulator::Create(sim::RigSimulatorOptions(), &still);
    auto codec = codec::CreateCodec((*rig)->codec());
    std::vector<cv::Mat> images;
    for (uint64_t i = 0; i < 5; ++i) {
      CameraFrame f;
      (*rig)->RenderFrame(i, &f);
      images.push_back(f.image);
    }
    codec::DecodedGroup decoded;
    EXPECT_TRUE((*codec)->Decode(images, &decoded));
    auto t = Triangulator::Create((*rig)->calibration());
    EXPECT_TRUE(t->Triangulate(&decoded, &depth));
    const cv::Matx33d& k = (*rig)->calibration().camera_matrix;
    encoding.width = depth.width();
    encoding.height = depth.height();
    encoding.fx = k(0, 0);
    encoding.fy = k(1, 1);
    encoding.cx = k(0, 2);
    encoding.cy = k(1, 2);
  }
};

TEST(DepthEncoding, RoundTripWithinHalfAUnitAndUnderTenMegabytesASecond) {
  const Reconstructed r;
  ASSERT_GT(r.depth.CountValid(), 50000);
  std::vector<uint8_t> z, tex;
  ASSERT_TRUE(EncodeDepth(r.depth, r.encoding, &z));
  ASSERT_TRUE(EncodeTexture(r.depth.texture, &tex));
  DepthField back;
  ASSERT_TRUE(DecodeDepth(r.encoding, z, &tex, &back));
  int valid_same = 0, n = 0;
  double worst_z = 0, worst_xy = 0;
  for (int y = 0; y < r.depth.height(); ++y)
    for (int x = 0; x < r.depth.width(); ++x) {
      const bool v = r.depth.valid(y, x) != 0;
      valid_same += v == (back.valid(y, x) != 0);
      ++n;
      if (!v) continue;
      const cv::Vec3f a = r.depth.points_mm(y, x), b = back.points_mm(y, x);
      worst_z = std::max(worst_z, static_cast<double>(std::abs(a[2] - b[2])));
      worst_xy = std::max(worst_xy, static_cast<double>(std::max(std::abs(a[0] - b[0]), std::abs(a[1] - b[1]))));
    }
  EXPECT_EQ(valid_same, n);
  // Half a 0.02 mm unit, plus float rounding at 700 mm (4e-5 mm).
  EXPECT_LE(worst_z, 0.0101);
  // x and y follow z along the pixel's ray (|x / z| < 0.4 in this view).
  EXPECT_LE(worst_xy, 0.0101 * 0.4 + 1e-3);
  EXPECT_EQ(cv::norm(back.texture, r.depth.texture, cv::NORM_INF), 0.0);
  const double per_second = 40.0 * static_cast<double>(z.size() + tex.size());
  std::printf("depth %zu bytes + texture %zu bytes per 3D frame: %.2f MB/s at 40 Hz (raw float points: %.1f MB/s)\n",
              z.size(), tex.size(), per_second / 1e6, 40.0 * r.depth.points_mm.total() * 12 / 1e6);
  // The depth topic's budget is depth alone: the texture (camera noise
  // compresses little) is optional, on a topic of its own.
  EXPECT_LT(40.0 * static_cast<double>(z.size()), 10e6);
}

TEST(DepthEncoding, BadInputGivesOneClearError) {
  const Reconstructed r;
  std::vector<uint8_t> z;
  DepthEncoding wrong = r.encoding;
  wrong.width = 320;
  Status s = EncodeDepth(r.depth, wrong, &z);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("640x480"), std::string::npos) << s.message();

  DepthEncoding coarse = r.encoding;
  coarse.z_unit_mm = 0.001;  // 16 bits reach 65 mm: the face is at ~480
  s = EncodeDepth(r.depth, coarse, &z);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("does not fit 16 bits"), std::string::npos) << s.message();

  ASSERT_TRUE(EncodeDepth(r.depth, r.encoding, &z));
  z.resize(z.size() / 2);  // cut in transit
  DepthField back;
  s = DecodeDepth(r.encoding, z, nullptr, &back);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("depth"), std::string::npos) << s.message();
  const std::vector<uint8_t> junk(100, 7);
  s = DecodeDepth(r.encoding, junk, nullptr, &back);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("no zstd frame"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace articula::io
