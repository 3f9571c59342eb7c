// A frame's rigid head pose from markers: the rotation and translation that
// carry the reference's marker positions onto the frame's, by absolute
// orientation (Horn's quaternions, no scale), with the markers that do not
// move rigidly with the head (a raised eyebrow, a marker the tracker lost)
// rejected one by one, worst first, until every marker kept agrees within
// outlier_mm. Forehead, nose and eye markers only: jaw and lip motion must
// not tilt the head.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/core/status.h"

namespace articula::reg {

struct RigidAlignOptions {
  // A marker this far from where the fit puts it does not move with the head
  // (mm). Marker positions are good to about 0.1 mm at the rig's scale; a
  // skin marker riding on muscle moves millimetres.
  double outlier_mm = 1.0;
  int min_markers = 4;  // kept after rejection; 3 determine a pose, a 4th checks it
  bool IsValid(std::string* error) const;
};

// A rigid transform, b = rotation * a + translation (mm). Every pose is
// named after its frames (frame_from_reference: a reference point into the
// frame's camera coordinates), so an inversion shows in the name.
struct RigidPose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

struct RigidAlignResult {
  RigidPose frame_from_reference;
  std::vector<bool> inlier;  // per marker: used in the final fit
  int inliers = 0;
  double rms_mm = 0;  // over the inliers, after the fit
};

// reference[i] and frame[i] are the same marker; `usable` (optional, same
// size) marks the markers the frame has (tracked, not lost). Fails, naming
// the counts, when fewer than min_markers usable markers agree.
Expected<RigidAlignResult> AlignRigid(const std::vector<Eigen::Vector3d>& reference,
                                      const std::vector<Eigen::Vector3d>& frame, const std::vector<bool>* usable,
                                      const RigidAlignOptions& options);

// The angle of the rotation between two rotations, degrees.
double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace articula::reg
