#include "pipeline/register/rigid_align.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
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

namespace {

// Absolute orientation without scale by Horn's unit quaternions: the
// rotation's quaternion is the eigenvector of the largest eigenvalue of a
// symmetric 4x4 matrix of the centred cross-covariance S. Least squares
// like Umeyama's SVD, but when the frame's points are the reference's the
// sums make S exactly symmetric, the matrix's first row and column are
// exactly zero off the diagonal, and the pose comes out as the identity
// exactly (the SVD's two factors agree only to rounding: 6e-16 off).
RigidPose FitPose(const std::vector<Eigen::Vector3d>& reference, const std::vector<Eigen::Vector3d>& frame,
                  const std::vector<size_t>& kept) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (size_t i : kept) ca += reference[i], cb += frame[i];
  ca /= static_cast<double>(kept.size());
  cb /= static_cast<double>(kept.size());
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();  // s(j, k) = sum of a_j b_k, centred
  for (size_t i : kept) {
    const Eigen::Vector3d a = reference[i] - ca, b = frame[i] - cb;
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) s(j, k) += a[j] * b[k];
  }
  const double xx = s(0, 0), xy = s(0, 1), xz = s(0, 2), yx = s(1, 0), yy = s(1, 1), yz = s(1, 2), zx = s(2, 0),
               zy = s(2, 1), zz = s(2, 2);
  Eigen::Matrix4d n;
  n << xx + yy + zz, yz - zy, zx - xz, xy - yx,
       yz - zy, xx - yy - zz, xy + yx, zx + xz,
       zx - xz, xy + yx, -xx + yy - zz, yz + zy,
       xy - yx, zx + xz, yz + zy, -xx - yy + zz;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(n);
  const Eigen::Vector4d q = eigen.eigenvectors().col(3);  // eigenvalues ascending
  RigidPose pose;
  pose.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  pose.translation = cb - pose.rotation * ca;
  return pose;
}

}  // namespace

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
    r.frame_from_reference = FitPose(reference, frame, kept);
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
