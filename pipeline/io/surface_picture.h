// A picture of a reconstructed surface a person can look at: the depth field
// seen from the camera, shaded by its normals under a light from upper left,
// warm-tinted by depth (near bright, far darker), invalid pixels dark blue-grey.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula::io {

cv::Mat3b RenderSurfacePicture(const DepthField& depth);
Status WriteSurfacePng(const DepthField& depth, const std::string& path);

}  // namespace articula::io
