// "ps3+2", the rig's default 5-pattern codec: three shifted high-frequency
// sinusoids plus a single-period quadrature pair, decoded per pixel with no
// spatial unwrapping and no dependence on other groups.
//
// Patterns (x = projector column, W = projector width, F = periods):
//   P0..P2  255 * 0.5 * (1 + cos(2 pi F x / W - 2 pi i / 3))   fine, i = 0, 1, 2
//   P3      255 * 0.5 * (1 + cos(2 pi x / W))                    coarse cosine
//   P4      255 * 0.5 * (1 + sin(2 pi x / W))                    coarse sine
// A camera pixel sees I = A + B cos(.) with ambient A and modulation B. The
// fine triple gives the wrapped phase phi, A and B. The coarse pair, with A
// subtracted, is B (cos phic, sin phic): atan2 gives phic without needing B,
// and the pair's amplitude must match B (a check against motion inside the
// group and against frames out of order). k = round((F phic - phi) / 2 pi),
// taken modulo F because both phases are periodic over W, gives the absolute
// column (phi / 2 pi + k) W / F. Texture is A + B, the full-light grey value.
//
// Why F = 8. Depth noise falls as 1/F: the column noise is
// sigma_col = (W / F) * sqrt(2/3) * sigma_I / B / (2 pi) for camera noise sigma_I.
// Unwrapping fails when the error of F phic - phi reaches pi. The coarse phase
// comes from two frames minus the estimated A, so sigma_phic = sqrt(4/3) sigma_I / B,
// and the unwrap residual in periods has sigma_r = F sqrt(4/3) sigma_I / (2 pi B).
// Pixels whose residual exceeds 0.4 period are rejected, so a wrong k needs an
// error beyond 0.6 period. At the mask threshold (modulation 3B = 55, B = 18)
// and a 200 Hz camera's sigma_I of 1.5 grey levels, F = 8 gives sigma_r = 0.12
// and a wrong order at 5 sigma (about 1 pixel in 2 million), while F = 16 would
// give 2.5 sigma (1 in 80): a speckle of 50 mm outliers on every face. F = 8
// keeps unwrapping safe down to the threshold; brighter pixels get both.
#pragma once

#include "pipeline/codec/codec.h"

namespace articula::codec {

class PhaseShift3Plus2 final : public Codec {
 public:
  static constexpr int kDefaultPeriods = 8;
  static constexpr double kDefaultThreshold = 55.0;
  // Residual of the period order, in periods, above which a pixel is rejected.
  static constexpr float kMaxUnwrapResidual = 0.4f;
  // Allowed ratio between coarse and fine amplitudes. Both see the same
  // albedo and light; defocus barely lowers the fine one at a 160-column
  // pitch; at the threshold (B = 18) noise moves the ratio by ~10%, so 1.5 is
  // a 5 sigma bound. Motion and desync break the relation.
  static constexpr float kMaxAmplitudeRatio = 1.5f;

  PhaseShift3Plus2(cv::Size projector, int periods, double threshold);
  const std::string& Name() const override { return name_; }
  int PatternCount() const override { return 5; }
  cv::Size ProjectorSize() const override { return projector_; }
  std::vector<cv::Mat1b> GeneratePatterns() const override;
  Status Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const override;

 private:
  std::string name_ = "ps3+2";
  cv::Size projector_;
  int periods_;
  float threshold_;
};

}  // namespace articula::codec
