// Hole filling of a depth field: gaps in the valid surface (projector
// shadows, dropouts, the mouth interior once teeth and tongue are removed)
// are filled along rows, first by linear interpolation of depth between the
// valid pixels on either side, then smoothed by polynomials of decreasing
// degree: each gap takes the least-squares polynomial through the measured
// pixels flanking it on both sides, of degree 9, or 7, 5, 3 where the flanks
// do not support a higher one or it would bulge away from the chord by more
// than max_bulge of the gap's length. A polynomial continues the surface's
// slope and curvature into the gap, so the fill joins both sides smoothly (a
// chord leaves a kink at each end) and a filled mouth, whose lips slope back
// into it, becomes a smooth concave surface behind them. (Smoothing the chord
// with fixed kernels cannot do that: positive ones can only flatten the join,
// and polynomial-preserving ones ring at the kink; docs/PERFORMANCE.md,
// "Tuning history".)
// Measured pixels are never changed; filled pixels become valid, and are
// flagged in the result.
//
// A gap is filled only when it lies inside a row (valid pixels on both
// sides, so nothing is extrapolated), is at most max_gap_px long, and its two
// ends agree in depth within max_step_mm (a gap between the face and the
// wall behind it is no hole). Points stay on the pixel rays of the field's
// pinhole grid: z is interpolated, x and y follow from the camera matrix.
// Written by hand: no packaged library fills depth gaps on rays.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula::preprocess {

struct HoleFillOptions {
  int max_gap_px = 120;                  // the mouth's width at the rig's scale, with margin
  double max_step_mm = 15;               // ends further apart in depth are two surfaces
  std::vector<int> degrees = {9, 7, 5, 3};  // tried in turn; empty: the linear fill only
  int flank_px = 12;                      // measured pixels used on each side of a gap
  double max_bulge = 0.25;                // of the gap's length (mm): beyond it, a lower degree
  bool IsValid(std::string* error) const;  // names the field and what was expected
};

struct HoleFillResult {
  cv::Mat1b filled;  // 255 where a pixel was filled
  int filled_pixels = 0;
  int gaps = 0;      // gaps filled
  int smoothed = 0;  // of them, the ones a polynomial replaced the chord in
};

// Fills *depth in place. `camera_matrix` is the grid's (the calibration's
// Kc); `region` (optional, 8-bit, the field's size) limits filling to its
// non-zero pixels: a gap is filled only if all its pixels lie in it.
Status FillHoles(const cv::Matx33d& camera_matrix, const HoleFillOptions& options, DepthField* depth,
                 HoleFillResult* result, const cv::Mat1b& region = cv::Mat1b());

}  // namespace articula::preprocess
