// Helpers shared by the codecs: sinusoid patterns, the three-step phase
// estimate on a row, and frame checks. Internal to pipeline/codec.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include <opencv2/core.hpp>

namespace articula::codec {

inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr float kTwoPiF = static_cast<float>(kTwoPi);
inline constexpr float kSqrt3F = 1.7320508075688772f;

// A projector image of vertical stripes: 255 * 0.5 * (1 + cos(2 pi x / pitch - shift)),
// rounded to 8 bits (the SLStudio convention, pixel centres at integer x).
cv::Mat1b SinusoidPattern(cv::Size projector, double pitch_px, double shift_rad);
// The three patterns of a three-step set (shifts 0, 2 pi / 3, 4 pi / 3).
void AppendThreeStep(cv::Size projector, double pitch_px, std::vector<cv::Mat1b>* patterns);

// A non-negative grey value rounded and clipped to 8 bits, branch-free.
// (Written as an integer clamp: the float std::min form does not vectorise.)
inline uint8_t ToGrey(float v) {
  const int i = static_cast<int>(v + 0.5f);
  return static_cast<uint8_t>(i > 255 ? 255 : i);
}

// Pixels of one row are processed in blocks of this many, with stack buffers,
// so decoding allocates nothing.
inline constexpr int kBlock = 256;

// Three-step phase of (I0, I1, I2) = A + B cos(phi - 2 pi i / 3) for n pixels:
// phase in [0, 2 pi), modulation hypot(2 I0 - I1 - I2, sqrt(3) (I1 - I2)) = 3 B,
// mean A. Uses OpenCV's vectorised atan2 (cv::hal::fastAtan32f, max error
// ~1e-4 rad, measured in tests/codec/pattern_util_test.cc).
void ThreeStepBlock(const uint8_t* i0, const uint8_t* i1, const uint8_t* i2, int n,
                    float* phase, float* modulation, float* mean);

}  // namespace articula::codec
