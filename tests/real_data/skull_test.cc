// Real captures from the SLStudio scanner: three codecs, one skull, one pose.
// Reconstructions from different codecs of these images must agree point by
// point, on the same (undistorted) camera grid.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/io/calibration_io.h"
#include "pipeline/io/image_io.h"
#include "pipeline/triangulate/triangulator.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

DepthField Reconstruct(const std::string& set, const std::string& codec_name, int frames_in_set) {
  const auto dir = ::articula::testing::SlstudioDir();
  auto calib = io::ReadCalibration((dir / "calibration.xml").string());
  EXPECT_TRUE(calib) << calib.message();
  codec::CodecOptions o;
  o.name = codec_name;
  o.projector_size = calib->projector_size;
  auto codec = codec::CreateCodec(o);
  EXPECT_TRUE(codec) << codec.message();
  EXPECT_EQ((*codec)->PatternCount(), frames_in_set);
  std::vector<cv::Mat> frames;
  for (int i = 0; i < frames_in_set; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frameSeq_%02d.png", i);
    auto image = io::ReadGreyImage((dir / set / name).string());
    EXPECT_TRUE(image) << image.message();
    frames.push_back(*image);
  }
  codec::DecodedGroup decoded;
  EXPECT_TRUE((*codec)->Decode(frames, &decoded));
  auto tri = Triangulator::Create(*calib);
  EXPECT_TRUE(tri) << tri.message();
  DepthField depth;
  EXPECT_TRUE(tri->Triangulate(&decoded, &depth));
  return depth;
}

struct Agreement {
  int common = 0;
  double median = 0, p90 = 0;
  double median_dz = 0;  // signed depth difference a - b: a bias, not noise
};

Agreement Compare(const DepthField& a, const DepthField& b) {
  std::vector<double> d, dz;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x)
      if (a.valid(y, x) && b.valid(y, x)) {
        d.push_back(cv::norm(cv::Vec3d(a.points_mm(y, x)) - cv::Vec3d(b.points_mm(y, x))));
        dz.push_back(a.points_mm(y, x)[2] - b.points_mm(y, x)[2]);
      }
  Agreement r;
  if (!dz.empty()) {
    std::nth_element(dz.begin(), dz.begin() + dz.size() / 2, dz.end());
    r.median_dz = dz[dz.size() / 2];
  }
  r.common = static_cast<int>(d.size());
  if (d.empty()) return r;
  std::sort(d.begin(), d.end());
  r.median = d[d.size() / 2];
  r.p90 = d[d.size() * 9 / 10];
  return r;
}

double DepthPercentile(const DepthField& f, double q) {
  std::vector<double> r;
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x)
      if (f.valid(y, x)) r.push_back(f.points_mm(y, x)[2]);
  std::sort(r.begin(), r.end());
  return r.empty() ? 0 : r[static_cast<size_t>(q * (r.size() - 1))];
}

TEST(Skull, PhaseShiftAndGrayCodeAgree) {
  ARTICULA_REQUIRE_SLSTUDIO();
  const DepthField ps = Reconstruct("skull_2x3", "ps2x3", 6);
  const DepthField gray = Reconstruct("skull_gray", "gray", 12);
  const Agreement a = Compare(ps, gray);
  std::printf("ps2x3 vs gray: %d common pixels, median %.3f mm, p90 %.3f mm, median dz %.3f mm; valid ps2x3 %d, gray %d\n",
              a.common, a.median, a.p90, a.median_dz, ps.CountValid(), gray.CountValid());
  EXPECT_GT(a.common, 80000);
  EXPECT_LE(a.median, 0.3);
  EXPECT_LE(a.p90, 0.8);
  EXPECT_LE(std::abs(a.median_dz), 0.2);  // measured -0.10: Gray stripe centres vs phase
  // The skull lies 300-550 mm from the camera (depth z): all but stray pixels (0.1% each side).
  for (const DepthField* f : {&ps, &gray}) {
    EXPECT_GT(DepthPercentile(*f, 0.001), 300.0);
    EXPECT_LT(DepthPercentile(*f, 0.999), 550.0);
  }
}

TEST(Skull, SinglePeriodPhaseShiftGivesTheSameShapeCoarsely) {
  ARTICULA_REQUIRE_SLSTUDIO();
  const DepthField ps = Reconstruct("skull_2x3", "ps2x3", 6);
  const DepthField ps3 = Reconstruct("skull_3ps", "ps3", 3);
  const Agreement a = Compare(ps, ps3);
  std::printf("ps2x3 vs ps3: %d common pixels, median %.3f mm, p90 %.3f mm, median dz %.3f mm\n", a.common, a.median,
              a.p90, a.median_dz);
  // One period over 1824 columns: the same phase noise is 16x the column
  // noise of ps2x3's fine phase. At the skull's modulation (~200, B ~ 67) and
  // ~2 grey levels of noise, sigma_phi = sqrt(2/3) 2 / 67 = 0.024 rad is 7
  // columns, about 3 mm at 0.47 mm per column: noise, not shape. Measured:
  // median 2.44 mm, p90 7.85 mm, median signed dz 0.14 mm. Bounds: 3 and
  // 9 mm for the spread; the same shape means no bias beyond 0.5 mm.
  EXPECT_GT(a.common, 80000);
  EXPECT_LE(a.median, 3.0);
  EXPECT_LE(a.p90, 9.0);
  EXPECT_LE(std::abs(a.median_dz), 0.5);
}

}  // namespace
}  // namespace articula
