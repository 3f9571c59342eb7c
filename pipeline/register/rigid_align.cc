#include "pipeline/register/rigid_align.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace articula::reg {

bool RigidAlignOptions::IsValid(std::string* error) const {
  if (!(outlier_mm > 0)) {
    *error = "rigid align: outlier_mm must be positive, got " + std::to_string(outlier_mm);
    return false;
  }
  if (min_markers < 3) {
    *error = "rigid align: min_markers must be at least 3 (a pose needs three points), got " +
             std::to_string(min_markers);
    return false;
  }
  return true;
}

double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  // Through the quaternion (atan2 inside): acos of the trace loses all
  // precision near zero, where the interesting answers are.
  return Eigen::AngleAxisd(Eigen::Quaterniond(a.transpose() * b)).angle() * 180 / M_PI;
}

Expected<RigidAlignResult> AlignRigid(const std::vector<Eigen::Vector3d>& reference,
                                      const std::vector<Eigen::Vector3d>& frame, const std::vector<bool>* usable,
                                      const RigidAlignOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const size_t n = reference.size();
  if (frame.size() != n || (usable && usable->size() != n))
    return Status::Error("rigid align: " + std::to_string(n) + " reference markers but " +
                         std::to_string(frame.size()) + " frame markers" +
                         (usable ? " and " + std::to_string(usable->size()) + " usable flags" : std::string()));
  RigidAlignResult r;
  r.inlier.assign(n, false);
  for (size_t i = 0; i < n; ++i) r.inlier[i] = !usable || (*usable)[i];
  const int usable_count = static_cast<int>(std::count(r.inlier.begin(), r.inlier.end(), true));
  for (;;) {
    std::vector<size_t> kept;
    for (size_t i = 0; i < n; ++i)
      if (r.inlier[i]) kept.push_back(i);
    if (static_cast<int>(kept.size()) < options.min_markers)
      return Status::Error("rigid align: " + std::to_string(kept.size()) + " of " + std::to_string(usable_count) +
                           " usable markers (of " + std::to_string(n) + ") move rigidly within " +
                           std::to_string(options.outlier_mm) + " mm; at least " +
                           std::to_string(options.min_markers) + " are needed");
    Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(kept.size())), dst(3, static_cast<Eigen::Index>(kept.size()));
    for (size_t k = 0; k < kept.size(); ++k) {
      src.col(static_cast<Eigen::Index>(k)) = reference[kept[k]];
      dst.col(static_cast<Eigen::Index>(k)) = frame[kept[k]];
    }
    const Eigen::Matrix4d m = Eigen::umeyama(src, dst, /*with_scaling=*/false);
    r.frame_from_reference.rotation = m.topLeftCorner<3, 3>();
    r.frame_from_reference.translation = m.topRightCorner<3, 1>();
    double worst = -1, sum2 = 0;
    size_t worst_i = 0;
    for (size_t i : kept) {
      const double e = (r.frame_from_reference.rotation * reference[i] + r.frame_from_reference.translation - frame[i]).norm();
      sum2 += e * e;
      if (e > worst) {
        worst = e;
        worst_i = i;
      }
    }
    r.inliers = static_cast<int>(kept.size());
    r.rms_mm = std::sqrt(sum2 / static_cast<double>(kept.size()));
    if (worst <= options.outlier_mm) return r;
    r.inlier[worst_i] = false;  // the worst goes; the others are fitted again without it
  }
}

}  // namespace articula::reg
