// "ps2x3": SLStudio's six-pattern codec. Frames 0-2 are a three-step phase
// shift with `periods` periods across the projector width, frames 3-5 a
// three-step single-period cue. Decoded exactly as that scanner documents it
// (shared/data/slstudio/README.md):
//   phi = atan2(sqrt(3) (I1 - I2), 2 I0 - I1 - I2) in [0, 2 pi)
//   k = round((periods * phi_cue - phi) / 2 pi)
//   up = (phi + 2 pi k) / periods * W / (2 pi)
//   valid where the fine modulation exceeds the threshold (55).
// k is not wrapped; a column outside the projector is rejected by the
// triangulator. Texture is A + B of the fine triple.
#pragma once

#include "pipeline/codec/codec.h"

namespace articula::codec {

class PhaseShift2x3 final : public Codec {
 public:
  static constexpr int kDefaultPeriods = 16;
  static constexpr double kDefaultThreshold = 55.0;

  PhaseShift2x3(cv::Size projector, int periods, double threshold);
  const std::string& Name() const override { return name_; }
  int PatternCount() const override { return 6; }
  cv::Size ProjectorSize() const override { return projector_; }
  std::vector<cv::Mat1b> GeneratePatterns() const override;
  Status Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const override;

 private:
  std::string name_ = "ps2x3";
  cv::Size projector_;
  int periods_;
  float threshold_;
};

}  // namespace articula::codec
