#include "pipeline/codec/phase_shift_3_plus_2.h"

#include <cmath>
#include <limits>

#include <opencv2/core/hal/hal.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "pipeline/codec/pattern_util.h"

namespace articula::codec {

namespace {

// Period order, column, validity and texture for one block of pixels; a
// separate function with restrict pointers so that GCC vectorises it.
void FinishBlock(const float* __restrict phi, const float* __restrict mod, const float* __restrict mean,
                 const float* __restrict cx, const float* __restrict cy, const float* __restrict phic, int n,
                 float f_periods, float pitch, float threshold, float* __restrict column, uint8_t* __restrict mask,
                 float* __restrict quality, uint8_t* __restrict texture) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inv_two_pi = 1.0f / kTwoPiF;
  const float max_residual = PhaseShift3Plus2::kMaxUnwrapResidual;
  const float max_ratio = PhaseShift3Plus2::kMaxAmplitudeRatio;
  for (int k = 0; k < n; ++k) {
    const float t = (f_periods * phic[k] - phi[k]) * inv_two_pi;  // in (-1, F)
    // Round to nearest by truncating t + 1.5 (> 0), which vectorises.
    const float order = static_cast<float>(static_cast<int>(t + 1.5f) - 1);
    const float residual = t - order;
    // Modulo F with selects (SSE2 has no 32-bit integer multiply).
    const float wrapped = order + (order < 0.0f ? f_periods : 0.0f) - (order >= f_periods ? f_periods : 0.0f);
    const float col = (phi[k] * inv_two_pi + wrapped) * pitch;
    // Coarse amplitude hypot(cx, cy) against the fine one, B = mod / 3.
    const float coarse3 = 3.0f * std::sqrt(cx[k] * cx[k] + cy[k] * cy[k]);
    // Bitwise & instead of && keeps the loop branch-free.
    const bool ok = (mod[k] > threshold) & (std::abs(residual) < max_residual) & (coarse3 < max_ratio * mod[k]) &
                    (mod[k] < max_ratio * coarse3);
    column[k] = ok ? col : nan;
    mask[k] = ok ? 255 : 0;
    quality[k] = mod[k];
    texture[k] = ToGrey(mean[k] + mod[k] * (1.0f / 3.0f));
  }
}

}  // namespace

PhaseShift3Plus2::PhaseShift3Plus2(cv::Size projector, int periods, double threshold)
    : projector_(projector), periods_(periods), threshold_(static_cast<float>(threshold)) {}

std::vector<cv::Mat1b> PhaseShift3Plus2::GeneratePatterns() const {
  const double fine_pitch = static_cast<double>(projector_.width) / periods_;
  const double coarse_pitch = projector_.width;
  std::vector<cv::Mat1b> patterns;
  AppendThreeStep(projector_, fine_pitch, &patterns);
  patterns.push_back(SinusoidPattern(projector_, coarse_pitch, 0.0));
  // sin(a) = cos(a - pi/2)
  patterns.push_back(SinusoidPattern(projector_, coarse_pitch, kTwoPi / 4));
  return patterns;
}

Status PhaseShift3Plus2::Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const {
  if (Status s = BeginDecode(frames, out); !s) return s;
  const cv::Size size = frames[0].size();

  const float f_periods = static_cast<float>(periods_);
  const float pitch = static_cast<float>(projector_.width) / f_periods;
  const float threshold = threshold_;

  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    float phi[kBlock], mod[kBlock], mean[kBlock], cx[kBlock], cy[kBlock], phic[kBlock];
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const uint8_t* f[5];
      for (int i = 0; i < 5; ++i) f[i] = frames[i].ptr<uint8_t>(y);
      for (int x0 = 0; x0 < size.width; x0 += kBlock) {
        const int n = std::min(kBlock, size.width - x0);
        ThreeStepBlock(f[0] + x0, f[1] + x0, f[2] + x0, n, phi, mod, mean);
        for (int k = 0; k < n; ++k) {
          cx[k] = f[3][x0 + k] - mean[k];
          cy[k] = f[4][x0 + k] - mean[k];
        }
        cv::hal::fastAtan32f(cy, cx, phic, n, false);
        FinishBlock(phi, mod, mean, cx, cy, phic, n, f_periods, pitch, threshold, out->column.ptr<float>(y) + x0,
                    out->mask.ptr<uint8_t>(y) + x0, out->quality.ptr<float>(y) + x0, out->texture.ptr<uint8_t>(y) + x0);
      }
    }
  });
  return Status::Ok();
}

}  // namespace articula::codec
