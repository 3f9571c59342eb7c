#include "pipeline/codec/phase_shift_3_plus_2.h"

#include <cmath>
#include <limits>

#include <opencv2/core/hal/hal.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "pipeline/codec/pattern_util.h"

namespace articula::codec {

PhaseShift3Plus2::PhaseShift3Plus2(cv::Size projector, int periods, double threshold)
    : projector_(projector), periods_(periods), threshold_(static_cast<float>(threshold)) {}

std::vector<cv::Mat1b> PhaseShift3Plus2::GeneratePatterns() const {
  const double fine_pitch = static_cast<double>(projector_.width) / periods_;
  const double coarse_pitch = projector_.width;
  std::vector<cv::Mat1b> patterns;
  for (int i = 0; i < 3; ++i) patterns.push_back(SinusoidPattern(projector_, fine_pitch, kTwoPi * i / 3));
  patterns.push_back(SinusoidPattern(projector_, coarse_pitch, 0.0));
  // sin(a) = cos(a - pi/2)
  patterns.push_back(SinusoidPattern(projector_, coarse_pitch, kTwoPi / 4));
  return patterns;
}

Status PhaseShift3Plus2::Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const {
  if (Status s = CheckFrames(frames); !s) return s;
  const cv::Size size = frames[0].size();
  out->column.create(size);
  out->texture.create(size);
  out->mask.create(size);
  out->quality.create(size);

  const int periods = periods_;
  const float f_periods = static_cast<float>(periods_);
  const float pitch = static_cast<float>(projector_.width) / f_periods;
  const float threshold = threshold_;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inv_two_pi = 1.0f / kTwoPiF;

  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    float phi[kBlock], mod[kBlock], mean[kBlock], cx[kBlock], cy[kBlock], phic[kBlock];
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const uint8_t* f[5];
      for (int i = 0; i < 5; ++i) f[i] = frames[i].ptr<uint8_t>(y);
      float* column = out->column.ptr<float>(y);
      uint8_t* texture = out->texture.ptr<uint8_t>(y);
      uint8_t* mask = out->mask.ptr<uint8_t>(y);
      float* quality = out->quality.ptr<float>(y);
      for (int x0 = 0; x0 < size.width; x0 += kBlock) {
        const int n = std::min(kBlock, size.width - x0);
        ThreeStepBlock(f[0] + x0, f[1] + x0, f[2] + x0, n, phi, mod, mean);
        for (int k = 0; k < n; ++k) {
          cx[k] = f[3][x0 + k] - mean[k];
          cy[k] = f[4][x0 + k] - mean[k];
        }
        cv::hal::fastAtan32f(cy, cx, phic, n, false);
        for (int k = 0; k < n; ++k) {
          const float t = (f_periods * phic[k] - phi[k]) * inv_two_pi;  // in (-1, F)
          const float order = std::nearbyint(t);
          const float residual = t - order;
          int ki = static_cast<int>(order);
          ki = ki < 0 ? ki + periods : (ki >= periods ? ki - periods : ki);
          const float col = (phi[k] * inv_two_pi + static_cast<float>(ki)) * pitch;
          // Coarse amplitude hypot(cx, cy) against the fine one, B = mod / 3.
          const float coarse3 = 3.0f * std::sqrt(cx[k] * cx[k] + cy[k] * cy[k]);
          const bool ok = mod[k] > threshold && std::abs(residual) < kMaxUnwrapResidual &&
                          coarse3 < kMaxAmplitudeRatio * mod[k] && mod[k] < kMaxAmplitudeRatio * coarse3;
          const int i = x0 + k;
          column[i] = ok ? col : nan;
          mask[i] = ok ? 255 : 0;
          quality[i] = mod[k];
          texture[i] = cv::saturate_cast<uint8_t>(mean[k] + mod[k] * (1.0f / 3.0f));
        }
      }
    }
  });
  return Status::Ok();
}

}  // namespace articula::codec
