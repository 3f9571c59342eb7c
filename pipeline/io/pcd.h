// Organized point clouds as PCL's PCD v0.7, binary. Fields x y z intensity
// (float32; mm, camera coordinates; intensity is the grey value 0-255),
// WIDTH x HEIGHT = the camera grid, row-major, NaN x y z where invalid (PCL's
// convention for organized clouds, is_dense false). PCL reads it as
// pcl::PointXYZI.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula::io {

std::string EncodePcd(const DepthField& depth);
Status WritePcd(const DepthField& depth, const std::string& path);

struct PointCloud {
  cv::Mat3f points_mm;  // NaN where invalid
  cv::Mat1f intensity;  // empty if the file has no intensity field
};
// Reads binary or ascii PCD with float x y z (and optionally intensity) fields.
Expected<PointCloud> ReadPcd(const std::string& path);

}  // namespace articula::io
