#include "pipeline/transfer/surface_fit.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "pipeline/transfer/point_index.h"

namespace articula::transfer {

bool SurfaceFitOptions::IsValid(std::string* error) const {
  if (rigid_iterations < 1 || !(rigid_trim > 0.1 && rigid_trim <= 1) || stiffness.empty() ||
      !std::all_of(stiffness.begin(), stiffness.end(), [](double a) { return a > 0; }) || iterations_per_stage < 1 ||
      !(max_distance_mm > 0) || !(max_normal_angle_deg > 0 && max_normal_angle_deg <= 180) || !(landmark_weight >= 0)) {
    *error = "surface fit: positive iterations and stiffness, trim in (0.1, 1], max distance > 0 and normal angle in "
             "(0, 180] expected";
    return false;
  }
  return true;
}

Eigen::Vector3f Similarity::operator()(const Eigen::Vector3f& p) const {
  return (scale * (rotation * p.cast<double>()) + translation).cast<float>();
}

std::vector<Eigen::Vector3f> VertexNormals(const Mesh& mesh) {
  std::vector<Eigen::Vector3f> n(mesh.vertices_mm.size(), Eigen::Vector3f::Zero());
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3f a = mesh.vertices_mm[static_cast<size_t>(f[0])], b = mesh.vertices_mm[static_cast<size_t>(f[1])],
                          c = mesh.vertices_mm[static_cast<size_t>(f[2])];
    const Eigen::Vector3f area = (b - a).cross(c - a);  // |area| = twice the triangle's
    for (int k = 0; k < 3; ++k) n[static_cast<size_t>(f[k])] += area;
  }
  for (Eigen::Vector3f& v : n)
    if (v.norm() > 0) v.normalize();
  return n;
}

std::vector<bool> BorderVertices(const Mesh& mesh) {
  std::map<std::pair<int, int>, int> uses;
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<bool> border(mesh.vertices_mm.size(), false);
  for (const auto& [e, n] : uses)
    if (n == 1) border[static_cast<size_t>(e.first)] = border[static_cast<size_t>(e.second)] = true;
  return border;
}

Expected<SurfaceFit> FitSurface(const Mesh& source, const Mesh& target, const Eigen::Vector3f& source_tip,
                                const Eigen::Vector3f& target_tip, const SurfaceFitOptions& options,
                                std::vector<LandmarkPair> landmarks) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  if (source.vertices_mm.size() < 10 || target.vertices_mm.size() < 10 || source.faces.empty() || target.faces.empty())
    return Status::Error("surface fit: source and target need vertices and faces");
  const PointIndex index(target.vertices_mm);
  const std::vector<Eigen::Vector3f> target_normals = VertexNormals(target);
  const std::vector<bool> target_border = BorderVertices(target);
  const size_t n = source.vertices_mm.size();
  SurfaceFit fit;

  // 1. Similarity by trimmed ICP from the nose tips.
  Similarity& s = fit.similarity;
  s.translation = (target_tip - source_tip).cast<double>();
  struct Pair {
    float distance_sq;
    size_t source;
    uint32_t target;
  };
  std::vector<Pair> pairs;
  for (int it = 0; it < options.rigid_iterations; ++it) {
    pairs.clear();
    for (size_t i = 0; i < n; i += 2) {
      const PointIndex::Hit h = index.Nearest(s(source.vertices_mm[i]));
      pairs.push_back({h.distance_sq, i, h.index});
    }
    const size_t keep = std::max<size_t>(3, static_cast<size_t>(options.rigid_trim * static_cast<double>(pairs.size())));
    std::nth_element(pairs.begin(), pairs.begin() + static_cast<std::ptrdiff_t>(keep - 1), pairs.end(),
                     [](const Pair& a, const Pair& b) { return a.distance_sq < b.distance_sq; });
    Eigen::MatrixXd src(3, static_cast<Eigen::Index>(keep)), dst(3, static_cast<Eigen::Index>(keep));
    double sq = 0;
    for (size_t k = 0; k < keep; ++k) {
      const size_t i = pairs[k].source;
      src.col(static_cast<Eigen::Index>(k)) = source.vertices_mm[i].cast<double>();
      // The foot on the nearest target vertex's tangent plane: pairs that
      // do not pull the surfaces along each other (point-to-plane).
      const Eigen::Vector3f x = s(source.vertices_mm[i]);
      const uint32_t c = pairs[k].target;
      const float along = target_normals[c].dot(x - target.vertices_mm[c]);
      const Eigen::Index col = static_cast<Eigen::Index>(k);
      for (Eigen::Index a = 0; a < 3; ++a) dst(a, col) = static_cast<double>(x[a] - along * target_normals[c][a]);
      sq += pairs[k].distance_sq;
    }
    fit.rigid_rms_mm = std::sqrt(sq / static_cast<double>(keep));
    const Eigen::Matrix4d t = Eigen::umeyama(src, dst, true);
    const double scale = t.block<3, 3>(0, 0).col(0).norm();
    Similarity next;
    next.scale = scale;
    next.rotation = t.block<3, 3>(0, 0) / scale;
    next.translation = t.block<3, 1>(0, 3);
    const double moved = (next.translation - s.translation).norm() + 100 * std::abs(next.scale - s.scale);
    s = next;
    if (moved < 1e-4) break;
  }

  // 2. Non-rigid: per-vertex displacements under a membrane, stiff to supple,
  // with the landmarks (the nose tips first) pulled to their targets.
  {
    uint32_t tip = 0;
    for (size_t i = 1; i < n; ++i)
      if ((source.vertices_mm[i] - source_tip).squaredNorm() < (source.vertices_mm[tip] - source_tip).squaredNorm())
        tip = static_cast<uint32_t>(i);
    landmarks.insert(landmarks.begin(), LandmarkPair{tip, target_tip});
  }
  for (const LandmarkPair& l : landmarks)
    if (l.source_vertex >= n) return Status::Error("surface fit: a landmark names a vertex the source does not have");
  std::vector<Eigen::Vector3f> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = s(source.vertices_mm[i]);
  std::vector<std::pair<int, int>> edges;
  {
    std::map<std::pair<int, int>, int> seen;
    for (const Eigen::Vector3i& f : source.faces)
      for (int k = 0; k < 3; ++k) {
        const int a = f[k], b = f[(k + 1) % 3];
        if (seen.emplace(std::make_pair(std::min(a, b), std::max(a, b)), 0).second) edges.emplace_back(std::min(a, b), std::max(a, b));
      }
  }
  const double cos_max = std::cos(options.max_normal_angle_deg * M_PI / 180);
  Eigen::MatrixX3d d = Eigen::MatrixX3d::Zero(static_cast<Eigen::Index>(n), 3);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  bool analysed = false;
  std::vector<Eigen::Vector3f> normals;
  Mesh moved = source;
  for (double alpha : options.stiffness)
    for (int it = 0; it < options.iterations_per_stage; ++it) {
      for (size_t i = 0; i < n; ++i) moved.vertices_mm[i] = v[i] + d.row(static_cast<Eigen::Index>(i)).transpose().cast<float>();
      normals = VertexNormals(moved);
      std::vector<Eigen::Triplet<double>> t;
      t.reserve(n + 4 * edges.size());
      Eigen::MatrixX3d rhs = Eigen::MatrixX3d::Zero(static_cast<Eigen::Index>(n), 3);
      size_t plausible = 0;
      double sq = 0;
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector3f x = moved.vertices_mm[i];
        const PointIndex::Hit h = index.Nearest(x);
        const Eigen::Vector3f c = target.vertices_mm[h.index], nc = target_normals[h.index];
        const Eigen::Vector3f foot = x - nc * nc.dot(x - c);
        const bool ok = !target_border[h.index] && (foot - x).norm() <= options.max_distance_mm &&
                        std::sqrt(h.distance_sq) <= 2 * options.max_distance_mm && normals[i].dot(nc) >= cos_max;
        const double w = ok ? 1.0 : 0.0;
        if (ok) {
          ++plausible;
          sq += (foot - x).squaredNorm();
        }
        t.emplace_back(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i), w + 1e-6);
        rhs.row(static_cast<Eigen::Index>(i)) = w * (foot - v[i]).cast<double>().transpose();
      }
      for (const LandmarkPair& l : landmarks) {
        const Eigen::Index i = l.source_vertex;
        t.emplace_back(i, i, options.landmark_weight);
        rhs.row(i) += options.landmark_weight * (l.target_point - v[l.source_vertex]).cast<double>().transpose();
      }
      for (const auto& [a, b] : edges) {
        t.emplace_back(a, a, alpha);
        t.emplace_back(b, b, alpha);
        t.emplace_back(a, b, -alpha);
        t.emplace_back(b, a, -alpha);
      }
      Eigen::SparseMatrix<double> A(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
      A.setFromTriplets(t.begin(), t.end());
      if (!analysed) {
        solver.analyzePattern(A);
        analysed = true;
      }
      solver.factorize(A);
      if (solver.info() != Eigen::Success) return Status::Error("surface fit: the system did not factorise");
      d = solver.solve(rhs);
      fit.plausible = static_cast<double>(plausible) / static_cast<double>(n);
      fit.rms_mm = plausible > 0 ? std::sqrt(sq / static_cast<double>(plausible)) : 0;
    }
  fit.fitted.resize(n);
  for (size_t i = 0; i < n; ++i) fit.fitted[i] = v[i] + d.row(static_cast<Eigen::Index>(i)).transpose().cast<float>();
  return fit;
}

}  // namespace articula::transfer
