#include "pipeline/codec/pattern_util.h"

#include <opencv2/core/hal/hal.hpp>

#include "pipeline/codec/codec.h"

namespace articula::codec {

cv::Mat1b SinusoidPattern(cv::Size projector, double pitch_px, double shift_rad) {
  cv::Mat1b row(1, projector.width);
  for (int x = 0; x < projector.width; ++x) {
    const double v = 255.0 * 0.5 * (1.0 + std::cos(kTwoPi * x / pitch_px - shift_rad));
    row(0, x) = cv::saturate_cast<uint8_t>(v);
  }
  cv::Mat1b pattern;
  cv::repeat(row, projector.height, 1, pattern);
  return pattern;
}

void AppendThreeStep(cv::Size projector, double pitch_px, std::vector<cv::Mat1b>* patterns) {
  for (int i = 0; i < 3; ++i) patterns->push_back(SinusoidPattern(projector, pitch_px, kTwoPi * i / 3));
}

void ThreeStepBlock(const uint8_t* i0, const uint8_t* i1, const uint8_t* i2, int n,
                    float* phase, float* modulation, float* mean) {
  float c[kBlock], s[kBlock];
  for (int k = 0; k < n; ++k) {
    const float a = i0[k], b = i1[k], d = i2[k];
    c[k] = 2.0f * a - b - d;
    s[k] = kSqrt3F * (b - d);
    modulation[k] = std::sqrt(c[k] * c[k] + s[k] * s[k]);
    mean[k] = (a + b + d) * (1.0f / 3.0f);
  }
  cv::hal::fastAtan32f(s, c, phase, n, /*angleInDegrees=*/false);
}

Status Codec::BeginDecode(std::span<const cv::Mat> frames, DecodedGroup* out) const {
  if (static_cast<int>(frames.size()) != PatternCount())
    return Status::Error("codec " + Name() + ": expected " + std::to_string(PatternCount()) +
                         " frames, got " + std::to_string(frames.size()));
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].empty() || frames[i].type() != CV_8UC1)
      return Status::Error("codec " + Name() + ": frame " + std::to_string(i) +
                           " is not an 8-bit grey image");
    if (frames[i].size() != frames[0].size())
      return Status::Error("codec " + Name() + ": frame " + std::to_string(i) + " is " +
                           std::to_string(frames[i].cols) + "x" + std::to_string(frames[i].rows) +
                           ", frame 0 is " + std::to_string(frames[0].cols) + "x" +
                           std::to_string(frames[0].rows));
  }
  const cv::Size size = frames[0].size();
  out->column.create(size);
  out->texture.create(size);
  out->mask.create(size);
  out->quality.create(size);
  return Status::Ok();
}

}  // namespace articula::codec
