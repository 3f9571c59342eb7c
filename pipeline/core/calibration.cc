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

// Bounds no real rig comes near, so that a corrupt or hostile value is
// refused before anything is allocated or computed from it.
constexpr int kMinSide = 16, kMaxSide = 8192;     // pixels, camera and projector
constexpr double kMaxFocalPx = 1e6;               // a focal length of 1,000,000 px
constexpr double kMaxDistortion = 1e6;            // per coefficient
constexpr double kMaxBaselineMm = 1e5;            // 100 m

Status CheckSize(const cv::Size& size, const char* name) {
  if (size.width < kMinSide || size.height < kMinSide || size.width > kMaxSide || size.height > kMaxSide)
    return Status::Error(std::string(name) + ": expected " + std::to_string(kMinSide) + ".." + std::to_string(kMaxSide) +
                         " pixels a side, got " + std::to_string(size.width) + "x" + std::to_string(size.height));
  return Status::Ok();
}

Status CheckIntrinsics(const cv::Matx33d& k, const cv::Size& size, const char* name) {
  if (!(k(0, 0) > 0 && k(1, 1) > 0 && k(0, 0) <= kMaxFocalPx && k(1, 1) <= kMaxFocalPx))
    return Status::Error(std::string(name) + ": expected positive finite focal lengths fx, fy up to 1e6 px");
  if (!(std::abs(k(0, 2)) <= 10.0 * size.width && std::abs(k(1, 2)) <= 10.0 * size.height && std::abs(k(0, 1)) <= k(0, 0)))
    return Status::Error(std::string(name) + ": expected a principal point near the image and a skew below fx");
  if (k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1)
    return Status::Error(std::string(name) +
                         ": expected an upper-triangular camera matrix with last row [0 0 1]");
  return Status::Ok();
}

}  // namespace

Status Calibration::Validate() const {
  if (Status s = CheckSize(camera_size, "frameWidth/frameHeight (camera image size)"); !s) return s;
  if (Status s = CheckSize(projector_size, "screenResX/screenResY (projector resolution)"); !s) return s;
  if (Status s = CheckIntrinsics(camera_matrix, camera_size, "Kc (camera matrix)"); !s) return s;
  if (Status s = CheckIntrinsics(projector_matrix, projector_size, "Kp (projector matrix)"); !s) return s;
  if (!IsSupportedDistortionLength(camera_distortion.size()))
    return Status::Error("kc (camera distortion): expected 4, 5, 8, 12 or 14 coefficients, got " +
                         std::to_string(camera_distortion.size()));
  if (!IsSupportedDistortionLength(projector_distortion.size()))
    return Status::Error("kp (projector distortion): expected 4, 5, 8, 12 or 14 coefficients, got " +
                         std::to_string(projector_distortion.size()));
  for (double k : camera_distortion)
    if (!(std::abs(k) <= kMaxDistortion)) return Status::Error("kc (camera distortion): expected finite values up to 1e6");
  for (double k : projector_distortion)
    if (!(std::abs(k) <= kMaxDistortion)) return Status::Error("kp (projector distortion): expected finite values up to 1e6");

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
  const double baseline = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  if (!(std::abs(t[0]) <= kMaxBaselineMm && std::abs(t[1]) <= kMaxBaselineMm && std::abs(t[2]) <= kMaxBaselineMm) ||
      !(baseline >= 1e-6 && baseline <= kMaxBaselineMm))
    return Status::Error("Tp (proj_from_cam translation): expected a finite, non-zero baseline up to 100 m, in mm");
  return Status::Ok();
}

}  // namespace articula
