#include "pipeline/synth/trajectory.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "pipeline/synth/paper_path.h"

namespace articula::synth {

bool TrajectoryOptions::IsValid(std::string* error) const {
  if (!(smoothness > 0) || !(variance_floor > 0) || !(edge_weight >= 0) || !(closure_weight > 0) ||
      !(closure_span > 0 && closure_span <= 1) || !(unknown_weight > 0)) {
    *error = "trajectory: smoothness, variance_floor, closure_weight, unknown_weight > 0, edge_weight >= 0 and "
             "0 < closure_span <= 1 expected";
    return false;
  }
  return true;
}

Expected<Eigen::MatrixXf> TrajectorySlots(const model::VisemeSpace& space, const std::vector<PhoneSlot>& slots,
                                          const TrajectoryOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const Eigen::Index k = space.components(), n = static_cast<Eigen::Index>(slots.size());
  if (n == 0) return Eigen::MatrixXf(k, 0);
  const ClusterIndex index(space);
  // Targets and weights per slot (whitened: a weight of 1 is one standard deviation of the component).
  Eigen::MatrixXd target = Eigen::MatrixXd::Zero(k, n), weight(k, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const PhoneSlot& s = slots[static_cast<size_t>(i)];
    const int c = index.Of(s.phone);
    const bool known = c >= 0 && space.clusters[static_cast<size_t>(c)].phone == s.phone;
    if (!known) {
      weight.col(i).setConstant(options.unknown_weight);
      if (c >= 0) target.col(i) = space.clusters[static_cast<size_t>(c)].core_mean;
      continue;
    }
    const model::PhoneCluster& cl = space.clusters[static_cast<size_t>(c)];
    target.col(i) = cl.core_mean;
    const double place = (static_cast<double>(s.slot_in_phone) + 0.5) / static_cast<double>(s.phone_slots);
    const bool closure = std::find(options.closures.begin(), options.closures.end(), s.phone) != options.closures.end();
    double shape;
    if (closure) {
      shape = std::abs(place - 0.5) <= options.closure_span / 2 ? options.closure_weight : options.edge_weight;
    } else {
      shape = place >= 1.0 / 3 && place <= 2.0 / 3 ? 1.0 : options.edge_weight;
    }
    for (Eigen::Index j = 0; j < k; ++j) {
      const double var = std::max(space.shape.variance[j], 1e-12);
      const double within = cl.covariance.rows() == k ? cl.covariance(j, j) : var;
      // Closures are pinned whatever their spread (it holds the release).
      const double spread = closure ? options.variance_floor * var : within + options.variance_floor * var;
      weight(j, i) = shape * var / spread;
    }
  }
  // Per component: (W + lambda D^T D) z = W m in whitened units, D the second difference.
  Eigen::MatrixXf out(k, n);
  std::vector<Eigen::Triplet<double>> t;
  Eigen::SparseMatrix<double> smooth(n, n);
  {
    std::vector<Eigen::Triplet<double>> d;
    for (Eigen::Index i = 1; i + 1 < n; ++i) {
      const Eigen::Index idx[3] = {i - 1, i, i + 1};
      const double c[3] = {1, -2, 1};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) d.emplace_back(idx[a], idx[b], options.smoothness * c[a] * c[b]);
    }
    smooth.setFromTriplets(d.begin(), d.end());
  }
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  for (Eigen::Index j = 0; j < k; ++j) {
    const double sd = std::sqrt(std::max(space.shape.variance[j], 1e-12));
    Eigen::SparseMatrix<double> A = smooth;
    for (Eigen::Index i = 0; i < n; ++i) A.coeffRef(i, i) += weight(j, i);
    if (j == 0) solver.analyzePattern(A);
    solver.factorize(A);
    if (solver.info() != Eigen::Success) return Status::Error("trajectory: the system did not factorise");
    const Eigen::VectorXd rhs = weight.row(j).transpose().cwiseProduct(target.row(j).transpose() / sd);
    out.row(j) = (solver.solve(rhs) * sd).cast<float>().transpose();
  }
  return out;
}

Expected<Eigen::MatrixXf> TrajectoryPath(const model::VisemeSpace& space, const std::vector<PhoneSlot>& slots,
                                         double fps, const TrajectoryOptions& options, double slot_s) {
  auto a = TrajectorySlots(space, slots, options);
  if (!a) return a.status();
  return SlotsToFrames(*a, slot_s, fps);
}

}  // namespace articula::synth
