#include "pipeline/register/marker_roles.h"

#include <algorithm>

namespace articula::reg {

bool MarkerRoleOptions::IsValid(std::string* error) const {
  if (!(rigid_fraction > 0.1 && rigid_fraction < 0.9)) {
    *error = "marker roles: rigid_fraction must be in (0.1, 0.9), got " + std::to_string(rigid_fraction);
    return false;
  }
  if (!(centre_band_mm > 0) || !(mouth_radius_mm > 0)) {
    *error = "marker roles: centre_band_mm and mouth_radius_mm must be positive";
    return false;
  }
  return true;
}

Expected<MarkerRoles> AssignMarkerRoles(const std::vector<Eigen::Vector3d>& points, const MarkerRoleOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const size_t n = points.size();
  if (n < 7)
    return Status::Error("marker roles: " + std::to_string(n) +
                         " markers on the reference (expected at least 4 on the upper face and 3 around the mouth)");
  double y_min = points[0].y(), y_max = y_min;
  std::vector<double> xs;
  for (const auto& p : points) {
    y_min = std::min(y_min, p.y());
    y_max = std::max(y_max, p.y());
    xs.push_back(p.x());
  }
  std::nth_element(xs.begin(), xs.begin() + static_cast<long>(n / 2), xs.end());
  const double x_mid = xs[n / 2];
  const double y_rigid = y_min + options.rigid_fraction * (y_max - y_min);
  const double y_half = 0.5 * (y_min + y_max);
  MarkerRoles roles;
  roles.rigid.assign(n, false);
  roles.mouth.assign(n, false);
  int central = 0;
  for (size_t i = 0; i < n; ++i) {
    roles.rigid[i] = points[i].y() <= y_rigid;
    roles.rigid_count += roles.rigid[i] ? 1 : 0;
    if (points[i].y() > y_half && std::abs(points[i].x() - x_mid) <= options.centre_band_mm) {
      roles.mouth_centre += points[i];
      ++central;
    }
  }
  if (central > 0) {
    roles.mouth_centre /= central;
    for (size_t i = 0; i < n; ++i) {
      roles.mouth[i] = (points[i] - roles.mouth_centre).norm() <= options.mouth_radius_mm;
      roles.mouth_count += roles.mouth[i] ? 1 : 0;
    }
  }
  if (roles.rigid_count < 4 || roles.mouth_count < 3)
    return Status::Error("marker roles: " + std::to_string(roles.rigid_count) + " markers on the upper face and " +
                         std::to_string(roles.mouth_count) +
                         " around the mouth (expected at least 4 and 3: are the markers in view?)");
  return roles;
}

}  // namespace articula::reg
