#include "pipeline/sim/default_rig.h"

namespace articula::sim {

Calibration DefaultRigCalibration() {
  Calibration c;
  c.camera_size = cv::Size(640, 480);
  c.projector_size = cv::Size(1280, 800);
  c.camera_matrix = cv::Matx33d(1200, 0, 319.5, 0, 1200, 239.5, 0, 0, 1);
  c.projector_matrix = cv::Matx33d(2400, 0, 639.5, 0, 2400, 399.5, 0, 0, 1);
  c.camera_distortion = std::vector<double>(5, 0.0);
  c.projector_distortion = std::vector<double>(5, 0.0);
  // Projector centre at (250, 0, 0) in camera coordinates, looking at (0, 0, 500).
  const cv::Vec3d centre(250, 0, 0);
  const cv::Vec3d z = cv::normalize(cv::Vec3d(0, 0, 500) - centre);
  const cv::Vec3d x = cv::normalize(cv::Vec3d(0, 1, 0).cross(z));
  const cv::Vec3d y = z.cross(x);
  // Rows of proj_from_cam are the projector axes in camera coordinates.
  c.proj_from_cam_rotation = cv::Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
  c.proj_from_cam_translation_mm = -(c.proj_from_cam_rotation * centre);
  return c;
}

Calibration DistortedRigCalibration() {
  Calibration c = DefaultRigCalibration();
  c.camera_distortion = {-0.12, 0.05, 0.0, 0.0, 0.0};
  return c;
}

}  // namespace articula::sim
