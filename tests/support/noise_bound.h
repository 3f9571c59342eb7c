// The depth noise a decoded pixel should show, derived from the camera
// noise (the derivation is in tests/triangulate/roundtrip_test.cc): for a
// three-step phase set with modulation 3B and mean A,
//   sigma_u = sqrt(2/3 s^2) / B * pitch / (2 pi),  s^2 = var(A) + 1/12,
// for Gray code a uniform error over one stripe, and sigma_p = |dp/du| sigma_u
// with |dp/du| measured by triangulating the decoded column + 0.5.
#pragma once

#include <cmath>
#include <numbers>
#include <string>

#include "pipeline/codec/gray_code.h"
#include "pipeline/core/depth_field.h"
#include "pipeline/sim/pattern_renderer.h"
#include "pipeline/triangulate/triangulator.h"

namespace articula::testing {

inline int FinePeriods(const std::string& codec) {
  if (codec == "ps3+2") return 8;
  if (codec == "ps2x3") return 16;
  return 1;
}

// Per-pixel predicted point error (mm), NaN where it cannot be predicted.
class NoiseBound {
 public:
  NoiseBound(const Calibration& calibration, const std::string& codec, const sim::RenderOptions& render)
      : render_(render), gray_(codec == "gray") {
    Calibration pinhole = calibration;
    pinhole.camera_distortion.assign(5, 0.0);
    tri_ = std::make_unique<Triangulator>(std::move(*Triangulator::Create(pinhole)));
    const double width = calibration.projector_size.width;
    stripe_ = gray_ ? std::ldexp(1.0, codec::GrayCode::ColumnBits(calibration.projector_size.width) - 10) : 0;
    pitch_ = width / FinePeriods(codec);
  }

  // Call once per depth field, then Sigma per pixel.
  void Prepare(const DepthField& depth) {
    codec::DecodedGroup shifted;
    shifted.column = depth.proj_column + 0.5f;
    shifted.mask = depth.valid.clone();
    shifted.texture = depth.texture.clone();
    shifted.quality = depth.quality.clone();
    (void)tri_->Triangulate(&shifted, &shifted_);
    depth_ = &depth;
  }

  double Sigma(int y, int x) const {
    const DepthField& d = *depth_;
    double sigma_u;
    if (gray_) {
      sigma_u = stripe_ / std::sqrt(12.0);
    } else {
      const double b = d.quality(y, x) / 3.0;
      const double a = d.texture(y, x) - b;
      const double s2 = sim::PixelVariance(render_, a) + 1.0 / 12.0;
      sigma_u = std::sqrt(2.0 / 3.0 * s2) / b * pitch_ / (2.0 * std::numbers::pi);
    }
    const double dpdu = cv::norm(cv::Vec3d(shifted_.points_mm(y, x)) - cv::Vec3d(d.points_mm(y, x))) / 0.5;
    return dpdu * sigma_u;
  }

 private:
  sim::RenderOptions render_;
  bool gray_;
  double stripe_ = 0, pitch_ = 0;
  std::unique_ptr<Triangulator> tri_;
  DepthField shifted_;
  const DepthField* depth_ = nullptr;
};

}  // namespace articula::testing
