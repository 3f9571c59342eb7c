// Weighted PCA (pipeline/model/weighted_pca.h): plain PCA when the weights
// are equal; with the mouth weighted, the mouth's motion leads and its
// component still carries what moves with it elsewhere; coordinates through
// the dual basis round-trip although the components are not orthogonal.
#include "pipeline/model/weighted_pca.h"

#include <random>

#include <gtest/gtest.h>

namespace articula::model {
namespace {

Eigen::MatrixXf Random(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g;
  Eigen::MatrixXf m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = g(rng);
  return m;
}

TEST(WeightedPca, EqualWeightsGivePlainPca) {
  // 30 dimensions with different spreads, 400 samples.
  Eigen::MatrixXf x = Random(30, 400, 1);
  for (int i = 0; i < 30; ++i) x.row(i) *= 1.0f + 0.3f * static_cast<float>(i);
  auto pca = FitWeightedPca(x, Eigen::VectorXf::Ones(30), {10});
  ASSERT_TRUE(pca) << pca.message();
  ASSERT_EQ(pca->components.cols(), 10);
  // Orthonormal, and the dual basis is the transpose.
  const Eigen::MatrixXf gram = pca->components.transpose() * pca->components;
  EXPECT_LT((gram - Eigen::MatrixXf::Identity(10, 10)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT((pca->dual - pca->components.transpose()).cwiseAbs().maxCoeff(), 1e-4);
  // The variances are the covariance's largest eigenvalues.
  const Eigen::MatrixXd c = (x.colwise() - pca->mean).cast<double>();
  const Eigen::MatrixXd cov = c * c.transpose() / 399.0;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  for (int j = 0; j < 10; ++j) {
    const double want = eig.eigenvalues()[29 - j];
    EXPECT_NEAR(pca->variance[j], want, 1e-6 * want) << j;
  }
  EXPECT_NEAR(pca->total_weighted_variance, cov.trace(), 1e-6 * cov.trace());
}

TEST(WeightedPca, CoordinatesRoundTripThroughTheDualBasis) {
  // 12 samples of 40 dimensions (rank 11) with uneven weights: the
  // components are not orthogonal, yet every sample is reproduced from all
  // 11 coordinates, and coordinates survive Reconstruct then Project.
  const Eigen::MatrixXf x = Random(40, 12, 2);
  Eigen::VectorXf w(40);
  for (int i = 0; i < 40; ++i) w[i] = i < 10 ? 1.0f : 0.05f;
  auto pca = FitWeightedPca(x, w, {50});
  ASSERT_TRUE(pca) << pca.message();
  ASSERT_EQ(pca->components.cols(), 11);  // the rank, not the 50 asked for
  const Eigen::MatrixXf gram = pca->components.transpose() * pca->components;
  EXPECT_GT((gram - Eigen::MatrixXf::Identity(11, 11)).cwiseAbs().maxCoeff(), 0.1);  // not orthonormal
  for (int j = 0; j < 12; ++j) {
    const Eigen::VectorXf back = Reconstruct(*pca, Project(*pca, x.col(j)));
    EXPECT_LT((back - x.col(j)).cwiseAbs().maxCoeff(), 1e-3) << "sample " << j;
  }
  const Eigen::VectorXf a = Random(11, 1, 3).col(0);
  EXPECT_LT((Project(*pca, Reconstruct(*pca, a)) - a).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(WeightedPca, TheMouthLeadsAndCarriesWhatMovesWithIt) {
  // A toy face: 10 mouth dimensions moved by speech (amplitude 1), 10 chin
  // dimensions moved with it (0.5), 10 eye dimensions moved by blinks
  // (amplitude 3, uncorrelated with speech in this sample: the blink factor
  // is made orthogonal to the speech factor, else their chance correlation,
  // about 1/sqrt(n), would rightly show in the component), plus a little noise.
  const int n = 500;
  Eigen::MatrixXf factors = Random(2, n, 4);
  for (int r = 0; r < 2; ++r) factors.row(r).array() -= factors.row(r).mean();
  factors.row(1) -= (factors.row(1).dot(factors.row(0)) / factors.row(0).squaredNorm()) * factors.row(0);
  const Eigen::MatrixXf noise = 0.01f * Random(30, n, 5);
  Eigen::MatrixXf x(30, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 10; ++i) {
      x(i, j) = factors(0, j) + noise(i, j);
      x(10 + i, j) = 0.5f * factors(0, j) + noise(10 + i, j);
      x(20 + i, j) = 3.0f * factors(1, j) + noise(20 + i, j);
    }
  const auto share = [](const Eigen::VectorXf& u, int from) { return u.segment(from, 10).squaredNorm() / u.squaredNorm(); };

  auto plain = FitWeightedPca(x, Eigen::VectorXf::Ones(30), {2});
  ASSERT_TRUE(plain) << plain.message();
  EXPECT_GT(share(plain->components.col(0), 20), 0.99);  // plain PCA: the blink first

  Eigen::VectorXf w = Eigen::VectorXf::Constant(30, 0.05f);
  w.head(10).setOnes();
  auto mouth = FitWeightedPca(x, w, {2});
  ASSERT_TRUE(mouth) << mouth.message();
  const Eigen::VectorXf u = mouth->components.col(0);
  EXPECT_LT(share(u, 20), 0.01);  // weighted: speech first, the blink out of it
  // In full dimension it still moves the chin by half the mouth's motion.
  EXPECT_NEAR(u.segment(10, 10).norm() / u.head(10).norm(), 0.5, 0.02);
  // And its coordinate is the speech factor's (up to sign and the
  // component's scale): correlation above 0.999.
  Eigen::VectorXf a(n);
  for (int j = 0; j < n; ++j) a[j] = Project(*mouth, x.col(j))[0];
  const Eigen::VectorXf f = factors.row(0).transpose();
  const float r = (a.array() - a.mean()).matrix().dot((f.array() - f.mean()).matrix()) /
                  ((a.array() - a.mean()).matrix().norm() * (f.array() - f.mean()).matrix().norm());
  EXPECT_GT(std::abs(r), 0.999f);
}

TEST(WeightedPca, BadInputIsNamed) {
  const Eigen::MatrixXf x = Random(5, 8, 6);
  EXPECT_NE(FitWeightedPca(x.leftCols(1), Eigen::VectorXf::Ones(5)).message().find("at least 2 samples"),
            std::string::npos);
  EXPECT_NE(FitWeightedPca(x, Eigen::VectorXf::Ones(4)).message().find("expected 5 weights"), std::string::npos);
  Eigen::VectorXf w = Eigen::VectorXf::Ones(5);
  w[3] = 0;
  EXPECT_NE(FitWeightedPca(x, w).message().find("weight 3 is 0"), std::string::npos);
  Eigen::MatrixXf bad = x;
  bad(2, 2) = std::nanf("");
  EXPECT_NE(FitWeightedPca(bad, Eigen::VectorXf::Ones(5)).message().find("NaN"), std::string::npos);
  const Eigen::MatrixXf same = Eigen::MatrixXf::Ones(5, 8);
  EXPECT_NE(FitWeightedPca(same, Eigen::VectorXf::Ones(5)).message().find("no variance"), std::string::npos);
  EXPECT_NE(FitWeightedPca(x, Eigen::VectorXf::Ones(5), {0}).message().find("components must be at least 1"),
            std::string::npos);
}

}  // namespace
}  // namespace articula::model

namespace articula::model {
namespace {

// The plain shares from the Gram matrix equal those of a plain PCA's SVD.
TEST(WeightedPca, PlainSharesFromTheGramMatrixMatchTheDecomposition) {
  Eigen::MatrixXf x(40, 30);
  std::mt19937 rng(4);
  std::normal_distribution<float> g;
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 40; ++i) x(i, j) = g(rng) * (1.0f + 0.5f * static_cast<float>(i % 7));
  auto plain = FitWeightedPca(x, Eigen::VectorXf::Ones(40), {8});
  ASSERT_TRUE(plain) << plain.message();
  const std::vector<double> shares = PlainVarianceShares(x, 8);
  ASSERT_EQ(shares.size(), 8u);
  for (int j = 0; j < 8; ++j)
    EXPECT_NEAR(shares[static_cast<size_t>(j)], plain->variance[j] / plain->total_weighted_variance, 1e-6) << j;
}

}  // namespace
}  // namespace articula::model
