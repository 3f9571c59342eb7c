// The result of reconstructing one pattern group: per camera pixel a 3D point,
// grey texture, validity, decoded projector column and decode quality.
//
// Pixel grid: the ideal (undistorted) pinhole grid of the camera matrix Kc.
// Pixel (x, y) holds the surface point on the ray K^-1 [x y 1]^T. With a lens
// that has distortion, the decoded maps are resampled onto this grid first
// (pipeline/triangulate/triangulator.h), the SLStudio convention.
#pragma once

#include <opencv2/core.hpp>

namespace articula {

struct DepthField {
  cv::Mat3f points_mm;    // camera coordinates, mm; NaN where !valid
  cv::Mat1b texture;      // grey value under full illumination
  cv::Mat1b valid;        // 255 where the point is valid, else 0
  cv::Mat1f proj_column;  // decoded projector column, px (pixel centres at integers)
  cv::Mat1f quality;      // codec signal strength, grey levels (see codec/codec.h)

  int width() const { return points_mm.cols; }
  int height() const { return points_mm.rows; }
  int CountValid() const { return valid.empty() ? 0 : cv::countNonZero(valid); }
};

}  // namespace articula
