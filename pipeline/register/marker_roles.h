// Which of a reference frame's markers anchor the head pose and which ring
// the mouth: decided from the constellation alone, so nobody labels
// markers by hand. The rig films an upright face, so the reference
// camera's y axis runs down the face:
// - rigid: markers in the upper rigid_fraction of the constellation's
//   height (forehead, around the eyes, the nose's bridge), which speech
//   does not move; AlignRigid rejects any that still do (a raised brow);
// - mouth: markers within mouth_radius_mm of the mouth's centre, which is
//   the centroid of the markers in the lower half on the face's centre line
//   (within centre_band_mm of the constellation's median x): the lips and
//   the chin's centre, not the cheeks.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/core/status.h"

namespace articula::reg {

struct MarkerRoleOptions {
  // The upper half: forehead, around the eyes, the nose's bridge down to
  // its middle (bone under the skin). On eight virtual-rig sessions the
  // worst pose error is 0.121-0.169 degrees and 0.094-0.111 mm (16 rigid
  // markers on the virtual head; docs/PERFORMANCE.md, "Tuning history").
  double rigid_fraction = 0.5;
  double centre_band_mm = 30;   // half width of the centre line's band: the mouth is 50 mm wide
  // The lips' corners sit 25-28 mm from the centre; the nose wings about 30.
  double mouth_radius_mm = 28.5;
  bool IsValid(std::string* error) const;
};

struct MarkerRoles {
  std::vector<bool> rigid, mouth;  // per marker
  Eigen::Vector3d mouth_centre = Eigen::Vector3d::Zero();
  int rigid_count = 0, mouth_count = 0;
};

// `points`: the reference markers in its camera coordinates (mm). Fails
// when fewer than 4 markers are rigid or fewer than 3 ring the mouth.
Expected<MarkerRoles> AssignMarkerRoles(const std::vector<Eigen::Vector3d>& points, const MarkerRoleOptions& options);

}  // namespace articula::reg
