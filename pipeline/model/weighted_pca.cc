#include "pipeline/model/weighted_pca.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace articula::model {

Expected<WeightedPca> FitWeightedPca(const Eigen::MatrixXf& samples, const Eigen::VectorXf& weights,
                                     const WeightedPcaOptions& options) {
  const Eigen::Index d = samples.rows(), n = samples.cols();
  if (n < 2) return Status::Error("weighted PCA: expected at least 2 samples, got " + std::to_string(n));
  if (d < 1) return Status::Error("weighted PCA: the samples have no dimensions");
  if (weights.size() != d)
    return Status::Error("weighted PCA: expected " + std::to_string(d) + " weights (one per dimension), got " +
                         std::to_string(weights.size()));
  for (Eigen::Index i = 0; i < d; ++i)
    if (!(std::isfinite(weights[i]) && weights[i] > 0))
      return Status::Error("weighted PCA: weight " + std::to_string(i) + " is " + std::to_string(weights[i]) +
                           "; expected a finite value > 0 (a floor, not 0, where a region should count little)");
  if (!samples.allFinite()) return Status::Error("weighted PCA: the samples hold NaN or infinite values");
  if (options.components < 1)
    return Status::Error("weighted PCA: components must be at least 1, got " + std::to_string(options.components));

  WeightedPca pca;
  pca.samples = static_cast<int>(n);
  pca.weights = weights;
  pca.mean = samples.rowwise().mean();
  // Double precision for the decomposition: the data's variance spans
  // several orders of magnitude between the mouth and the floor. Only the
  // weighted matrix is kept: the components come back through 1/w.
  const Eigen::VectorXd w = weights.cast<double>();
  const Eigen::MatrixXd weighted = w.asDiagonal() * (samples.colwise() - pca.mean).cast<double>();
  Eigen::BDCSVD<Eigen::MatrixXd> svd(weighted, Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  // Rank: singular values above round-off of the largest.
  const double tol = s.size() > 0 ? s[0] * 1e-9 * static_cast<double>(std::max(d, n)) : 0;
  Eigen::Index rank = 0;
  while (rank < s.size() && s[rank] > tol) ++rank;
  if (rank == 0) return Status::Error("weighted PCA: every sample is the same (no variance)");
  const Eigen::Index k = std::min<Eigen::Index>(options.components, rank);
  pca.total_weighted_variance = s.squaredNorm() / static_cast<double>(n - 1);
  pca.variance = s.head(k).array().square() / static_cast<double>(n - 1);
  const Eigen::MatrixXd components =
      w.cwiseInverse().asDiagonal() * (weighted * (svd.matrixV().leftCols(k) * s.head(k).cwiseInverse().asDiagonal()));
  pca.components = components.cast<float>();
  pca.dual = DualBasis(components);
  return pca;
}

Eigen::MatrixXf DualBasis(const Eigen::MatrixXd& components) {
  const Eigen::MatrixXd gram = components.transpose() * components;
  return gram.ldlt().solve(components.transpose()).cast<float>();
}

std::vector<double> PlainVarianceShares(const Eigen::MatrixXf& samples, int components) {
  const Eigen::Index n = samples.cols();
  if (n < 2) return {};
  const Eigen::VectorXf mean = samples.rowwise().mean();
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(n, n);
  // Block by block: the Gram matrix in double without a double copy of the samples.
  constexpr Eigen::Index kBlock = 4096;
  for (Eigen::Index r = 0; r < samples.rows(); r += kBlock) {
    const Eigen::Index rows = std::min(kBlock, samples.rows() - r);
    const Eigen::MatrixXd block = (samples.middleRows(r, rows).colwise() - mean.segment(r, rows)).cast<double>();
    gram.noalias() += block.transpose() * block;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gram, Eigen::EigenvaluesOnly);
  const Eigen::VectorXd& ev = eig.eigenvalues();  // ascending
  const double total = std::max(ev.sum(), 1e-300);
  std::vector<double> out;
  for (Eigen::Index j = n - 1; j >= 0 && static_cast<int>(out.size()) < components; --j)
    out.push_back(std::max(0.0, ev[j]) / total);
  return out;
}

Eigen::VectorXf Project(const WeightedPca& pca, const Eigen::VectorXf& x) { return pca.dual * (x - pca.mean); }

Eigen::VectorXf Reconstruct(const WeightedPca& pca, const Eigen::VectorXf& coordinates) {
  return pca.mean + pca.components * coordinates;
}

}  // namespace articula::model
