// Synthetic round trip for every codec: generate its patterns, render them onto
// analytic scenes through a known calibration with camera noise, decode,
// triangulate, and compare with the exact geometry.
//
// The bound, derived per pixel (phase-shift codecs). A pixel of a three-step
// set reads I_k = A + B cos(phi - 2 pi k / 3) + n_k. With C = 2 I0 - I1 - I2,
// S = sqrt(3) (I1 - I2), phi = atan2(S, C) and C^2 + S^2 = 9 B^2 = M^2. To
// first order dphi = (C dS - S dC) / M^2, and for independent noise of
// variance s^2, Var(S) = Var(C) = 6 s^2 and Cov(S, C) = 0, so
//   Var(phi) = 6 s^2 / M^2 = (2/3) s^2 / B^2.
// The camera noise is s^2 = read^2 + shot * I + 1/12 (8-bit rounding, uniform
// over one level), evaluated at the pixel's mean A. The column is
// u = phi / 2 pi * pitch, so sigma_u = sigma_phi * pitch / (2 pi), where pitch
// is the projector width over the fine period count; with a correct period
// order the coarse frames do not enter. The point moves along its ray by
// |dp/du| per column (measured by triangulating u + 0.5), so the predicted
// point error is sigma_p = |dp/du| sigma_u, and the RMS over pixels must come
// out at sqrt(mean(sigma_p^2)). Gray code: the decoded stripe centre is off by
// a uniform error over one stripe of 2^m columns, sigma_u = 2^m / sqrt(12).
// Allowed: 1.25 x the prediction (second-order terms, 8-bit projector
// patterns ~0.002 rad, and the sampling of the RMS); with camera distortion the
// bilinear resampling averages neighbouring columns and can only lower it.
// Outliers (error > 6 sigma_p: a wrong period order or a wrong Gray bit) must
// be under 0.1% of valid pixels; the ps3+2 design argument puts wrong orders at
// 1 in 10^6 at the mask threshold.
#include <cmath>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/pattern_renderer.h"
#include "pipeline/speech/coarticulation.h"
#include "pipeline/triangulate/triangulator.h"
#include "tests/support/noise_bound.h"

namespace articula {
namespace {

struct Case {
  std::string codec;
  std::string scene;
  bool distorted;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.codec << "/" << c.scene << (c.distorted ? "/distorted" : ""); }

sim::Scene MakeScene(const std::string& name) {
  if (name == "plane") return sim::PlaneScene();
  if (name == "sphere") return sim::SphereScene();
  if (name == "face") {
    sim::HeadPose pose;
    pose.articulation = speech::PhoneTarget("aa");  // mouth open: lips, teeth, tongue
    return sim::FaceScene(pose);
  }
  return sim::StepScene();
}

class RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(RoundTrip, DepthErrorWithinNoiseBound) {
  const Case& c = GetParam();
  const Calibration calib = c.distorted ? sim::DistortedRigCalibration() : sim::DefaultRigCalibration();
  codec::CodecOptions options;
  options.name = c.codec;
  options.projector_size = calib.projector_size;
  auto codec = codec::CreateCodec(options);
  ASSERT_TRUE(codec) << codec.message();
  sim::RenderOptions render;
  render.seed = 7;
  const sim::RenderedGroup group = sim::RenderPatterns(MakeScene(c.scene), calib, (*codec)->GeneratePatterns(), render);

  std::vector<cv::Mat> frames(group.frames.begin(), group.frames.end());
  codec::DecodedGroup decoded;
  ASSERT_TRUE((*codec)->Decode(frames, &decoded));
  auto tri = Triangulator::Create(calib);
  ASSERT_TRUE(tri) << tri.message();
  DepthField depth;
  ASSERT_TRUE(tri->Triangulate(&decoded, &depth));

  // The predicted error per pixel (tests/support/noise_bound.h implements
  // the derivation above; dp/du comes from triangulating the resampled
  // columns + 0.5 with a distortion-free copy of the calibration).
  ::articula::testing::NoiseBound bound(calib, c.codec, render);
  bound.Prepare(depth);

  double sum_e2 = 0, sum_pred2 = 0;
  int n = 0, outliers = 0, lit_clean = 0, lit_clean_valid = 0;
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      const bool clean = group.truth.lit(y, x) && !group.truth.edge(y, x);
      lit_clean += clean;
      if (!depth.valid(y, x)) continue;
      lit_clean_valid += clean;
      if (!clean) continue;
      const cv::Vec3d p(depth.points_mm(y, x)), truth(group.truth.points_mm(y, x));
      const double e = cv::norm(p - truth);
      const double sigma_p = bound.Sigma(y, x);
      if (!std::isfinite(sigma_p)) continue;
      if (e > 6.0 * sigma_p) {
        ++outliers;
        continue;
      }
      sum_e2 += e * e;
      sum_pred2 += sigma_p * sigma_p;
      ++n;
    }
  }
  ASSERT_GT(n, 20000) << "too few clean valid pixels to judge";
  const double rms = std::sqrt(sum_e2 / n), predicted = std::sqrt(sum_pred2 / n);
  const double valid_fraction = static_cast<double>(lit_clean_valid) / lit_clean;
  RecordProperty("rms_mm", std::to_string(rms));
  RecordProperty("predicted_rms_mm", std::to_string(predicted));
  std::printf("%-6s %-7s %-9s rms %.4f mm  predicted %.4f mm  ratio %.3f  outliers %d/%d  valid %.2f%% of lit\n",
              c.codec.c_str(), c.scene.c_str(), c.distorted ? "distorted" : "pinhole", rms, predicted, rms / predicted,
              outliers, n + outliers, 100 * valid_fraction);
  EXPECT_LT(rms, 1.25 * predicted);
  EXPECT_LT(outliers, 0.001 * (n + outliers));
  // Lit pixels away from edges have modulation well above the threshold except
  // on the sphere's limb, where the projector grazes (cos < 0.2); with the
  // rig's 26.6 degree triangulation angle that band is under 4% of the lit
  // area (measured 96.9-97.1% for phase codecs, 98.8-99.0% for gray). On
  // the open-mouthed face the cavity (albedo 0.06), the irises (0.15) and the
  // grazing sides of the head are below the threshold by design: measured
  // 94.0-94.1% valid, bound 93%.
  EXPECT_GT(valid_fraction, c.scene == "face" ? 0.93 : 0.96);
}

std::vector<Case> AllCases() {
  std::vector<Case> cases;
  for (const char* codec : {"ps3+2", "ps2x3", "ps3", "gray"})
    for (const char* scene : {"plane", "sphere", "step"}) cases.push_back({codec, scene, false});
  for (const char* codec : {"ps3+2", "ps2x3", "ps3", "gray"}) cases.push_back({codec, "sphere", true});
  cases.push_back({"ps3+2", "face", false});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(AllCodecs, RoundTrip, ::testing::ValuesIn(AllCases()), [](const auto& info) {
  std::string name = info.param.codec + "_" + info.param.scene + (info.param.distorted ? "_distorted" : "");
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
});

}  // namespace
}  // namespace articula
