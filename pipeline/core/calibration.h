// Camera-projector calibration: intrinsics of both devices, the projector's
// pose relative to the camera (proj_from_cam: x_proj = R * x_cam + t, mm) and
// the image sizes. Field names on disk follow SLStudio (see pipeline/io/
// calibration_io.h); this struct is the in-memory form every stage uses.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"

namespace articula {

struct Calibration {
  cv::Matx33d camera_matrix = cv::Matx33d::eye();
  std::vector<double> camera_distortion = std::vector<double>(5, 0.0);  // k1 k2 p1 p2 k3 [...]
  cv::Matx33d projector_matrix = cv::Matx33d::eye();
  std::vector<double> projector_distortion = std::vector<double>(5, 0.0);
  cv::Matx33d proj_from_cam_rotation = cv::Matx33d::eye();
  cv::Vec3d proj_from_cam_translation_mm = cv::Vec3d(0, 0, 0);
  cv::Size camera_size;     // camera image width x height, px
  cv::Size projector_size;  // projector resolution width x height, px

  // Checks the internal consistency: positive sizes and focal lengths,
  // a proper rotation, a supported distortion length, a non-zero baseline.
  Status Validate() const;

  bool HasCameraDistortion() const;
  // Projector centre in camera coordinates, mm: -R^T t.
  cv::Vec3d ProjectorCentreInCam() const;
};

// Number of coefficients OpenCV accepts in a distortion vector.
bool IsSupportedDistortionLength(size_t n);

}  // namespace articula
