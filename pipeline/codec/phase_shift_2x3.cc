#include "pipeline/codec/phase_shift_2x3.h"

#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "pipeline/codec/pattern_util.h"

namespace articula::codec {

PhaseShift2x3::PhaseShift2x3(cv::Size projector, int periods, double threshold)
    : projector_(projector), periods_(periods), threshold_(static_cast<float>(threshold)) {}

std::vector<cv::Mat1b> PhaseShift2x3::GeneratePatterns() const {
  std::vector<cv::Mat1b> patterns;
  const double fine_pitch = static_cast<double>(projector_.width) / periods_;
  AppendThreeStep(projector_, fine_pitch, &patterns);
  AppendThreeStep(projector_, projector_.width, &patterns);
  return patterns;
}

Status PhaseShift2x3::Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const {
  if (Status s = BeginDecode(frames, out); !s) return s;
  const cv::Size size = frames[0].size();

  const float f_periods = static_cast<float>(periods_);
  const float scale = static_cast<float>(projector_.width) / (f_periods * kTwoPiF);
  const float threshold = threshold_;
  const float nan = std::numeric_limits<float>::quiet_NaN();

  tbb::parallel_for(tbb::blocked_range<int>(0, size.height), [&](const tbb::blocked_range<int>& rows) {
    float phi[kBlock], mod[kBlock], mean[kBlock], phic[kBlock], modc[kBlock], meanc[kBlock];
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const uint8_t* f[6];
      for (int i = 0; i < 6; ++i) f[i] = frames[i].ptr<uint8_t>(y);
      float* column = out->column.ptr<float>(y);
      uint8_t* texture = out->texture.ptr<uint8_t>(y);
      uint8_t* mask = out->mask.ptr<uint8_t>(y);
      float* quality = out->quality.ptr<float>(y);
      for (int x0 = 0; x0 < size.width; x0 += kBlock) {
        const int n = std::min(kBlock, size.width - x0);
        ThreeStepBlock(f[0] + x0, f[1] + x0, f[2] + x0, n, phi, mod, mean);
        ThreeStepBlock(f[3] + x0, f[4] + x0, f[5] + x0, n, phic, modc, meanc);
        for (int k = 0; k < n; ++k) {
          const float order = std::nearbyint((f_periods * phic[k] - phi[k]) / kTwoPiF);
          const bool ok = mod[k] > threshold;
          const int i = x0 + k;
          column[i] = ok ? (phi[k] + kTwoPiF * order) * scale : nan;
          mask[i] = ok ? 255 : 0;
          quality[i] = mod[k];
          texture[i] = ToGrey(mean[k] + mod[k] * (1.0f / 3.0f));
        }
      }
    }
  });
  return Status::Ok();
}

}  // namespace articula::codec
