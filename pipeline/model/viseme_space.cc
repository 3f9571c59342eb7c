#include "pipeline/model/viseme_space.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace articula::model {

int ShapeVectorOf(const VisemeSpace& space, const std::string& shape_bytes, const std::string& valid_bytes,
                  Eigen::VectorXf* x) {
  const size_t m = space.vertices.size();
  x->resize(static_cast<Eigen::Index>(3 * m));
  const float* shape = reinterpret_cast<const float*>(shape_bytes.data());
  const size_t n = shape_bytes.size() / 12;
  int missing = 0;
  for (size_t i = 0; i < m; ++i) {
    const uint32_t v = space.vertices[i];
    const bool ok = v < n && v < valid_bytes.size() && valid_bytes[v] != 0 && std::isfinite(shape[3 * v]) &&
                    std::isfinite(shape[3 * v + 1]) && std::isfinite(shape[3 * v + 2]);
    for (int c = 0; c < 3; ++c) {
      const Eigen::Index j = static_cast<Eigen::Index>(3 * i) + c;
      (*x)[j] = ok ? shape[3 * v + static_cast<size_t>(c)] : space.shape.mean[j];
    }
    missing += ok ? 0 : 1;
  }
  return missing;
}

std::vector<Eigen::Vector3f> FaceAt(const VisemeSpace& space, const Eigen::VectorXf& coordinates) {
  const Eigen::VectorXf x = Reconstruct(space.shape, coordinates);
  std::vector<Eigen::Vector3f> out(space.vertices.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = x.segment<3>(static_cast<Eigen::Index>(3 * i));
  return out;
}

std::vector<cv::Vec3f> FacePointsAt(const VisemeSpace& space, const Eigen::VectorXf& coordinates) {
  const Eigen::VectorXf x = Reconstruct(space.shape, coordinates);
  std::vector<cv::Vec3f> out(space.vertices.size());
  for (size_t i = 0; i < out.size(); ++i) {
    const Eigen::Index j = static_cast<Eigen::Index>(3 * i);
    out[i] = {x[j], x[j + 1], x[j + 2]};
  }
  return out;
}

NearestPhone NearestCluster(const VisemeSpace& space, const Eigen::VectorXf& a) {
  NearestPhone best;
  best.distance = std::numeric_limits<double>::infinity();
  const Eigen::Index k = a.size();
  for (size_t c = 0; c < space.clusters.size(); ++c) {
    const Eigen::VectorXd& centre = space.clusters[c].core_mean;
    if (centre.size() != k) continue;
    double d2 = 0;
    for (Eigen::Index j = 0; j < k; ++j) {
      const double sd = std::sqrt(std::max(space.shape.variance[j], 1e-12));
      const double d = (a[j] - centre[j]) / sd;
      d2 += d * d;
    }
    if (d2 < best.distance * best.distance || best.cluster < 0) {
      best.cluster = static_cast<int>(c);
      best.distance = std::sqrt(d2);
    }
  }
  if (best.cluster < 0) best.distance = 0;
  return best;
}

}  // namespace articula::model
