#include "pipeline/core/calibration.h"

#include <cmath>
#include <sstream>

namespace articula {

bool IsSupportedDistortionLength(size_t n) {
  return n == 4 || n == 5 || n == 8 || n == 12 || n == 14;
}

bool Calibration::HasCameraDistortion() const {
  for (double k : camera_distortion)
    if (k != 0.0) return true;
  return false;
}

cv::Vec3d Calibration::ProjectorCentreInCam() const {
  return -(proj_from_cam_rotation.t() * proj_from_cam_translation_mm);
}

namespace {

Status CheckIntrinsics(const cv::Matx33d& k, const char* name) {
  if (!(k(0, 0) > 0 && k(1, 1) > 0) || !std::isfinite(k(0, 2)) || !std::isfinite(k(1, 2)))
    return Status::Error(std::string(name) + ": expected positive finite focal lengths fx, fy");
  if (k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1)
    return Status::Error(std::string(name) +
                         ": expected an upper-triangular camera matrix with last row [0 0 1]");
  return Status::Ok();
}

}  // namespace

Status Calibration::Validate() const {
  if (camera_size.width <= 0 || camera_size.height <= 0)
    return Status::Error("frameWidth/frameHeight: expected a positive camera image size");
  if (projector_size.width <= 0 || projector_size.height <= 0)
    return Status::Error("screenResX/screenResY: expected a positive projector resolution");
  if (Status s = CheckIntrinsics(camera_matrix, "Kc (camera matrix)"); !s) return s;
  if (Status s = CheckIntrinsics(projector_matrix, "Kp (projector matrix)"); !s) return s;
  if (!IsSupportedDistortionLength(camera_distortion.size()))
    return Status::Error("kc (camera distortion): expected 4, 5, 8, 12 or 14 coefficients, got " +
                         std::to_string(camera_distortion.size()));
  if (!IsSupportedDistortionLength(projector_distortion.size()))
    return Status::Error("kp (projector distortion): expected 4, 5, 8, 12 or 14 coefficients, got " +
                         std::to_string(projector_distortion.size()));
  for (double k : camera_distortion)
    if (!std::isfinite(k)) return Status::Error("kc (camera distortion): expected finite values");

  // A calibration stored in single precision (SLStudio writes floats) is
  // orthonormal to about 1e-7; 1e-4 still rejects anything that is not a
  // rotation (a scaled, sheared or reflected matrix) by orders of magnitude.
  const cv::Matx33d& r = proj_from_cam_rotation;
  const double ortho_error = cv::norm(r.t() * r - cv::Matx33d::eye(), cv::NORM_INF);
  const double det = cv::determinant(r);
  if (!std::isfinite(ortho_error) || ortho_error > 1e-4 || std::abs(det - 1.0) > 1e-4) {
    std::ostringstream msg;
    msg << "Rp (proj_from_cam rotation): expected a rotation matrix (R^T R = I, det = +1), got "
        << "max |R^T R - I| = " << ortho_error << ", det = " << det;
    return Status::Error(msg.str());
  }
  const cv::Vec3d& t = proj_from_cam_translation_mm;
  if (!std::isfinite(t[0]) || !std::isfinite(t[1]) || !std::isfinite(t[2]) || cv::norm(t) < 1e-6)
    return Status::Error("Tp (proj_from_cam translation): expected a finite, non-zero baseline in mm");
  return Status::Ok();
}

}  // namespace articula
