#include "pipeline/transfer/point_index.h"

#include <limits>

#include <nanoflann.hpp>

namespace articula::transfer {

namespace {

struct Cloud {
  const std::vector<Eigen::Vector3f>* points;
  size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return (*points)[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Tree3 = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 3, uint32_t>;

}  // namespace

struct PointIndex::Tree {
  Cloud cloud;
  Tree3 tree;
  explicit Tree(const std::vector<Eigen::Vector3f>* p)
      : cloud{p}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    tree.buildIndex();
  }
};

PointIndex::PointIndex(std::vector<Eigen::Vector3f> points)
    : points_(std::move(points)), tree_(std::make_unique<Tree>(&points_)) {}

PointIndex::~PointIndex() = default;

PointIndex::Hit PointIndex::Nearest(const Eigen::Vector3f& q) const {
  Hit h;
  h.distance_sq = std::numeric_limits<float>::infinity();
  if (points_.empty()) return h;
  tree_->tree.knnSearch(q.data(), 1, &h.index, &h.distance_sq);
  return h;
}

std::vector<PointIndex::Hit> PointIndex::Nearest(const Eigen::Vector3f& q, size_t k) const {
  std::vector<uint32_t> idx(k);
  std::vector<float> d(k);
  const size_t n = points_.empty() ? 0 : tree_->tree.knnSearch(q.data(), k, idx.data(), d.data());
  std::vector<Hit> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = {idx[i], d[i]};
  return out;
}

}  // namespace articula::transfer
