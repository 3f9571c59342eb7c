// Weighted PCA, the viseme space's basis: principal components of mean-
// centred shape vectors with a weight per dimension (the mouth region high,
// the rest of the face at a small floor), returned in full dimension so
// each component moves the whole face with the motion the mouth's motion
// comes with.
//
// With the samples as the columns of X (d x n), X_c = X - mean and
// X_w = diag(w) X_c = U S V^T (thin SVD, Eigen's BDCSVD), component j is
//   u_j = (1 / s_j) sum_i V_ij x_c,i   (= diag(1/w) U_j),
// the weighted principal direction taken back through the unweighted
// samples. These are not orthogonal unless w is constant, so coordinates
// come from the dual basis: a = pinv([u_1..u_k]) (x - mean). With w = 1 this
// is plain PCA (orthonormal components, dual = transpose).
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "pipeline/core/status.h"

namespace articula::model {

struct WeightedPcaOptions {
  int components = 50;  // kept; fewer if the samples have lower rank
};

struct WeightedPca {
  Eigen::VectorXf mean;                // d
  Eigen::VectorXf weights;             // d, > 0
  Eigen::MatrixXf components;          // d x k: u_j in full dimension
  Eigen::MatrixXf dual;                // k x d: a = dual * (x - mean)
  Eigen::VectorXd variance;            // k: s_j^2 / (n - 1), the weighted variance along u_j
  double total_weighted_variance = 0;  // of all n - 1 directions, so variance / total is the share explained
  int samples = 0;
};

// `samples`: d x n, one shape vector per column (n >= 2). `weights`: d
// finite positive values. Errors name what was expected.
Expected<WeightedPca> FitWeightedPca(const Eigen::MatrixXf& samples, const Eigen::VectorXf& weights,
                                     const WeightedPcaOptions& options = {});

// Plain (unweighted) PCA's share of the total variance per component, the
// first `components`, from the eigenvalues of the n x n Gram matrix of the
// centred samples: what the weighting is compared with, without a second
// decomposition of the d x n data.
std::vector<double> PlainVarianceShares(const Eigen::MatrixXf& samples, int components);

// Coordinates of x (d) in the space, and back.
Eigen::VectorXf Project(const WeightedPca& pca, const Eigen::VectorXf& x);
// The dual basis of components C (d x k): (C^T C)^-1 C^T, solved on the
// k x k Gram matrix, so that Project returns a basis's own coordinates.
Eigen::MatrixXf DualBasis(const Eigen::MatrixXd& components);
Eigen::VectorXf Reconstruct(const WeightedPca& pca, const Eigen::VectorXf& coordinates);

}  // namespace articula::model
