// "ps3": a single three-step phase shift with `periods` periods (default 1,
// as SLStudio's 3-step set). With one period the phase is absolute; with more
// it is wrapped and only meaningful for a scene known to lie within one
// period. up = phi / 2 pi * W / periods; valid where modulation > threshold.
// Coarse by nature: the whole projector width maps onto 2 pi, so a phase
// error of 0.01 rad is 3 projector columns (1824 wide).
#pragma once

#include "pipeline/codec/codec.h"

namespace articula::codec {

class PhaseShift3 final : public Codec {
 public:
  static constexpr int kDefaultPeriods = 1;
  static constexpr double kDefaultThreshold = 55.0;

  PhaseShift3(cv::Size projector, int periods, double threshold);
  const std::string& Name() const override { return name_; }
  int PatternCount() const override { return 3; }
  cv::Size ProjectorSize() const override { return projector_; }
  std::vector<cv::Mat1b> GeneratePatterns() const override;
  Status Decode(std::span<const cv::Mat> frames, DecodedGroup* out) const override;

 private:
  std::string name_ = "ps3";
  cv::Size projector_;
  int periods_;
  float threshold_;
};

}  // namespace articula::codec
