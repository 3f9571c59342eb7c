// Camera ray / projector column plane intersection.
//
// The plane of projector column u, in projector coordinates, is
// n(u) . x = 0 with n(u) = (Kp00, Kp01, Kp02 - u). In camera coordinates a
// pixel's ray is s * d, d = Kc^-1 [x y 1]^T, and x_proj = R x_cam + t, so
//   s = -n(u) . t / (n(u) . R d) = (u tz - a . t) / (a . R d - u (R d)_z),  a = n(0).
// Everything but u is fixed by the calibration, so Create() precomputes per
// pixel a . R d, (R d)_y and (R d)_z; a frame then costs a few multiply-adds
// and two divisions per pixel (the second checks the projector row), in
// vectorised blocks.
//
// Lens distortion (the SLStudio convention, shared/data/slstudio/README.md):
// the decoded column map, mask, texture and quality are resampled from the raw
// camera grid onto the ideal pinhole grid of Kc (cv::initUndistortRectifyMap
// with Kc as the new camera matrix, bilinear cv::remap). A resampled pixel is
// valid only if all four raw neighbours it interpolates were decoded, so no
// column is ever blended with an undecoded one. Projector distortion kp is
// ignored, as the reference scanner does. Without camera distortion the
// resampling is skipped. Before resampling, raw pixels whose column lies
// outside the projector, or jumps by more than max_column_step_px to its right
// or lower neighbour, are dropped: bilinear weights across a discontinuity (an
// occlusion, the wrap of a single-period phase) would invent columns between
// two surfaces that belong to neither.
//
// A pixel is invalid where the ray meets the plane at less than
// min_ray_plane_angle_deg (depth there is unbounded by a tiny column error),
// behind the camera or projector, or outside the projector image (column
// outside [-0.5, W - 0.5] or row outside [-0.5 - margin, H - 0.5 + margin]).
#pragma once

#include <opencv2/core.hpp>

#include "pipeline/codec/codec.h"
#include "pipeline/core/calibration.h"
#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula {

class Triangulator {
 public:
  struct Options {
    double min_ray_plane_angle_deg = 4.0;
    // Tolerance on the projector row test, px: the row is not decoded, only
    // predicted, and ignoring kp shifts it by a few pixels near the corners.
    double projector_row_margin_px = 8.0;
    // Largest column change between raw neighbours that is still one surface
    // (only used when resampling). Steep surfaces move 4-7 projector columns
    // per camera pixel on these rigs, and single-period ps3 noise differs by
    // ~10 columns between neighbours; a wrong period order of ps2x3 jumps by
    // 114 (1824 / 16). 48 keeps the first two and catches the third.
    double max_column_step_px = 48.0;
    bool IsValid(std::string* error) const;
  };

  static Expected<Triangulator> Create(const Calibration& calibration, const Options& options);
  static Expected<Triangulator> Create(const Calibration& calibration) { return Create(calibration, Options()); }

  // decoded must be on the camera grid of the calibration. Consumes *decoded:
  // without resampling its maps move into *out by swapping buffers, so both
  // objects keep their allocations for the next group and nothing is copied;
  // afterwards *decoded holds unspecified contents.
  Status Triangulate(codec::DecodedGroup* decoded, DepthField* out) const;

  const Calibration& calibration() const { return calibration_; }

 private:
  Triangulator() = default;
  void IntersectRows(int row_begin, int row_end, DepthField* out) const;
  void MaskForResampling(const codec::DecodedGroup& decoded, cv::Mat1b* mask) const;

  Calibration calibration_;
  Options options_;
  bool resample_ = false;
  cv::Mat map_fixed_, map_interp_;  // cv::convertMaps output for fast remap
  // Per pixel, on the output grid.
  cv::Mat1f den_a_;  // a . R d
  cv::Mat1f rd_y_, rd_z_;
  // Constants.
  double kp00_ = 0, kp01_ = 0, kp02_ = 0, kp11_ = 0, kp12_ = 0;
  double a_dot_t_ = 0;
  cv::Vec3d t_;
  cv::Matx33d kc_inv_;
  double sin2_min_angle_ = 0;
};

}  // namespace articula
