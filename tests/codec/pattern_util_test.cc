// The shared phase arithmetic: OpenCV's vectorised atan2 is accurate enough,
// and the three-step estimate inverts the SLStudio pattern formula.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/core/hal/hal.hpp>

#include "pipeline/codec/pattern_util.h"

namespace articula::codec {
namespace {

TEST(PatternUtil, FastAtanIsAccurateToTwoTenthsOfAMilliradian) {
  // The decode noise of a good pixel is ~0.005-0.02 rad; the arctangent must
  // add nothing visible: require 2e-4 rad over the full circle (ps3+2's pitch
  // of 160 columns turns that into 0.005 column).
  const int n = 100000;
  std::vector<float> ys(n), xs(n), out(n);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * (i + 0.5) / n;
    const double r = 1.0 + 300.0 * (i % 7) / 7.0;
    ys[i] = static_cast<float>(r * std::sin(a));
    xs[i] = static_cast<float>(r * std::cos(a));
  }
  cv::hal::fastAtan32f(ys.data(), xs.data(), out.data(), n, false);
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * (i + 0.5) / n;
    double e = std::abs(out[i] - a);
    e = std::min(e, 2 * std::numbers::pi - e);
    worst = std::max(worst, e);
  }
  EXPECT_LT(worst, 2e-4);
}

TEST(PatternUtil, SinusoidPatternFollowsTheScannerFormula) {
  const cv::Mat1b p = SinusoidPattern(cv::Size(1824, 2), 1824.0 / 16, 2 * std::numbers::pi / 3);
  for (int x : {0, 1, 57, 113, 1000, 1823}) {
    const double v = 255.0 * 0.5 * (1 + std::cos(2 * std::numbers::pi * x / (1824.0 / 16) - 2 * std::numbers::pi / 3));
    EXPECT_NEAR(p(1, x), v, 0.5) << "x = " << x;
  }
}

TEST(PatternUtil, ThreeStepRecoversPhaseModulationAndMean) {
  // I_k = A + B cos(phi - 2 pi k / 3), A = 100, B = 60, integer-rounded.
  uint8_t i0[kBlock], i1[kBlock], i2[kBlock];
  float phase[kBlock], mod[kBlock], mean[kBlock];
  const int n = 200;
  for (int k = 0; k < n; ++k) {
    const double phi = 2 * std::numbers::pi * k / n;
    i0[k] = static_cast<uint8_t>(std::lround(100 + 60 * std::cos(phi)));
    i1[k] = static_cast<uint8_t>(std::lround(100 + 60 * std::cos(phi - 2 * std::numbers::pi / 3)));
    i2[k] = static_cast<uint8_t>(std::lround(100 + 60 * std::cos(phi - 4 * std::numbers::pi / 3)));
  }
  ThreeStepBlock(i0, i1, i2, n, phase, mod, mean);
  for (int k = 0; k < n; ++k) {
    const double phi = 2 * std::numbers::pi * k / n;
    double e = std::abs(phase[k] - phi);
    e = std::min(e, 2 * std::numbers::pi - e);
    // Rounding each frame by <= 0.5: phase error <= sqrt(2/3)*0.5*sqrt(3)/B ~ 0.012 rad.
    EXPECT_LT(e, 0.012) << k;
    EXPECT_NEAR(mod[k], 180.0, 1.5);  // 3 B
    EXPECT_NEAR(mean[k], 100.0, 0.5);
  }
}

}  // namespace
}  // namespace articula::codec
