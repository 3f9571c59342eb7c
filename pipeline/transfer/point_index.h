// Nearest points among a fixed set of 3D points: a k-d tree (Debian's
// nanoflann). What the fits of articulation transfer look correspondences
// up in.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace articula::transfer {

class PointIndex {
 public:
  // The points are copied; the index is built once.
  explicit PointIndex(std::vector<Eigen::Vector3f> points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  struct Hit {
    uint32_t index = 0;
    float distance_sq = 0;
  };
  // The nearest point (the index is empty: distance_sq infinite).
  Hit Nearest(const Eigen::Vector3f& q) const;
  // The k nearest, nearest first.
  std::vector<Hit> Nearest(const Eigen::Vector3f& q, size_t k) const;
  const std::vector<Eigen::Vector3f>& points() const { return points_; }

 private:
  struct Tree;
  std::vector<Eigen::Vector3f> points_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace articula::transfer
