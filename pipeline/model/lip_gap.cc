#include "pipeline/model/lip_gap.h"

#include <cmath>
#include <limits>

namespace articula::model {

namespace {

int NearestVertex(const std::vector<Eigen::Vector3f>& vertices, const Eigen::Vector3d& p) {
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < vertices.size(); ++i) {
    const double d = (vertices[i].cast<double>() - p).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

}  // namespace

LipVertices FindLipVertices(const std::vector<Eigen::Vector3f>& vertices,
                            const std::vector<Eigen::Vector3d>& mouth_markers) {
  LipVertices lips;
  if (mouth_markers.size() < 2 || vertices.empty()) return lips;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& m : mouth_markers) centre += m;
  centre /= static_cast<double>(mouth_markers.size());
  const Eigen::Vector3d* up = nullptr;
  const Eigen::Vector3d* down = nullptr;
  for (const auto& m : mouth_markers) {
    const Eigen::Vector3d** side = m.y() < centre.y() ? &up : &down;
    if (*side == nullptr || std::abs(m.x() - centre.x()) < std::abs((*side)->x() - centre.x())) *side = &m;
  }
  if (up == nullptr || down == nullptr) return lips;
  lips.upper = NearestVertex(vertices, *up);
  lips.lower = NearestVertex(vertices, *down);
  if (lips.upper == lips.lower) return LipVertices();
  lips.reference_distance_mm = (vertices[static_cast<size_t>(lips.upper)] - vertices[static_cast<size_t>(lips.lower)]).norm();
  return lips;
}

double LipGapMm(const LipVertices& lips, const Eigen::VectorXf& shape) {
  if (!lips.found()) return 0;
  const Eigen::Vector3f u = shape.segment<3>(3 * lips.upper), l = shape.segment<3>(3 * lips.lower);
  return (u - l).norm() - lips.reference_distance_mm;
}

}  // namespace articula::model
