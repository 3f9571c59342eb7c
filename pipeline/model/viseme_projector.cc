#include "pipeline/model/viseme_projector.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace articula::model {

Expected<VisemeProjector> VisemeProjector::Create(const VisemeSpace& space) {
  const size_t m = space.vertices.size();
  const Eigen::Index d = static_cast<Eigen::Index>(3 * m);
  const int k = space.components();
  if (m == 0 || k == 0) return Status::Error("the viseme space has no shape vertices or no components");
  if (space.shape.mean.size() != d || space.shape.dual.cols() != d || space.shape.dual.rows() != k ||
      space.shape.variance.size() != k)
    return Status::Error("the viseme space's shape basis does not fit its " + std::to_string(m) +
                         " shape vertices and " + std::to_string(k) + " components");
  const size_t n = space.reference.vertex_count();
  for (uint32_t v : space.vertices)
    if (v >= n) return Status::Error("a shape vertex of the viseme space is past its reference's " + std::to_string(n) +
                                     " vertices");
  VisemeProjector p;
  p.vertices_ = space.vertices;
  p.reference_vertices_ = n;
  p.mean_ = space.shape.mean;
  p.dual_ = space.shape.dual;
  p.centred_.resize(d);
  p.sd_.resize(static_cast<size_t>(k));
  for (int j = 0; j < k; ++j) p.sd_[static_cast<size_t>(j)] = std::sqrt(std::max(space.shape.variance[j], 1e-12));
  // NearestCluster passes over clusters whose core mean has another size;
  // the reader refuses those, so all are kept here.
  size_t usable = 0;
  for (const PhoneCluster& c : space.clusters) usable += c.core_mean.size() == k ? 1 : 0;
  p.centres_.resize(k, static_cast<Eigen::Index>(usable));
  for (size_t c = 0, col = 0; c < space.clusters.size(); ++c) {
    if (space.clusters[c].core_mean.size() != k) continue;
    p.centres_.col(static_cast<Eigen::Index>(col++)) = space.clusters[c].core_mean;
    p.phones_.push_back(space.clusters[c].phone);
    p.visemes_.push_back(c < space.cluster_visemes.size() ? space.cluster_visemes[c] : std::string());
  }
  return p;
}

Status VisemeProjector::Project(const float* shape, const uint8_t* valid, size_t n, VisemeProjection* out) {
  if (n != reference_vertices_)
    return Status::Error("viseme projection: the frame has " + std::to_string(n) + " reference vertices, the space's " +
                         "reference " + std::to_string(reference_vertices_));
  const size_t m = vertices_.size();
  float* __restrict x = centred_.data();
  const float* __restrict mean = mean_.data();
  int missing = 0;
  for (size_t i = 0; i < m; ++i) {
    const size_t v = vertices_[i];
    const float* s = shape + 3 * v;
    const bool ok = valid[v] != 0 && std::isfinite(s[0]) && std::isfinite(s[1]) && std::isfinite(s[2]);
    // Missing: the mean's value, so x - mean is exactly 0 (as ShapeVectorOf then Project).
    for (size_t c = 0; c < 3; ++c) x[3 * i + c] = ok ? s[c] - mean[3 * i + c] : 0.0f;
    missing += ok ? 0 : 1;
  }
  out->coordinates.resize(dual_.rows());  // a no-op once sized
  out->coordinates.noalias() = dual_ * centred_;
  out->missing_vertices = missing;
  // NearestCluster's arithmetic, term for term, so the distance is the same.
  out->cluster = -1;
  out->distance = 0;
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Index k = dual_.rows();
  for (Eigen::Index c = 0; c < centres_.cols(); ++c) {
    double d2 = 0;
    for (Eigen::Index j = 0; j < k; ++j) {
      const double dj = (out->coordinates[j] - centres_(j, c)) / sd_[static_cast<size_t>(j)];
      d2 += dj * dj;
    }
    if (d2 < best) {
      best = d2;
      out->cluster = static_cast<int>(c);
    }
  }
  if (out->cluster >= 0) out->distance = std::sqrt(best);
  return Status::Ok();
}

std::string ReferenceDifference(const proto::RegistrationReference& a, const proto::RegistrationReference& b,
                                double tolerance_mm) {
  if (a.vertex_count() != b.vertex_count())
    return std::to_string(a.vertex_count()) + " vertices against " + std::to_string(b.vertex_count());
  const size_t n = a.vertex_count();
  if (a.vertices().size() != 12 * n || b.vertices().size() != 12 * n)
    return "the vertices do not fit the vertex count " + std::to_string(n);
  const float* va = reinterpret_cast<const float*>(a.vertices().data());
  const float* vb = reinterpret_cast<const float*>(b.vertices().data());
  double worst = 0;
  size_t worst_vertex = 0;
  for (size_t i = 0; i < n; ++i) {
    double off = 0;
    for (size_t c = 0; c < 3; ++c) {
      const double e = std::abs(static_cast<double>(va[3 * i + c]) - vb[3 * i + c]);
      if (!(e <= off)) off = std::isnan(e) ? std::numeric_limits<double>::infinity() : e;  // NaN: apart
    }
    if (off > worst) {
      worst = off;
      worst_vertex = i;
    }
  }
  if (worst <= tolerance_mm) return "";
  char line[160];
  std::snprintf(line, sizeof line, "vertex %zu of %zu is %.4g mm apart (at most %.4g mm allowed)", worst_vertex, n,
                worst, tolerance_mm);
  return line;
}

}  // namespace articula::model
