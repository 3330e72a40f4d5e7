#include "core/kinematics/normal_equations.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <limits>
#include <random>

#include "core/kinematics/kinematics.h"
#include "tests/core/kinematics/test_models.h"

namespace mc {
namespace {

// Dense sum_m w J^T J and sum_m w J^T r from the full marker Jacobians.
void DenseNormalEquations(const Model& model, const KinematicsData& data,
                          const MarkerPositions& targets, const std::vector<char>& use,
                          Eigen::MatrixXd* hessian, Eigen::VectorXd* gradient) {
  *hessian = Eigen::MatrixXd::Zero(model.num_dof(), model.num_dof());
  *gradient = Eigen::VectorXd::Zero(model.num_dof());
  Jacobian3X jacobian(3, model.num_dof());
  for (int m = 0; m < model.num_markers(); ++m) {
    if (!use[m]) continue;
    MarkerJacobian(model, data, m, jacobian);
    const double w = model.marker(m).weight;
    *hessian += w * jacobian.transpose() * jacobian;
    *gradient += w * jacobian.transpose() * (data.marker_in_world[m] - targets.row(m).transpose());
  }
}

TEST(TreeSymmetricMatrixTest, RowsFollowTheChains) {
  std::mt19937 rng(41);
  const Model model = test::RandomTreeModel(rng, 25, 0);
  const TreeSymmetricMatrix matrix(model);
  ASSERT_EQ(matrix.size(), model.num_dof());
  for (int k = 0; k < model.num_dof(); ++k) {
    const std::vector<int>& support = model.LinkSupport(model.dof(k).link);
    ASSERT_GE(matrix.row_length(k), 1);
    EXPECT_EQ(matrix.chain(k)[matrix.row_length(k) - 1], k);
    for (int p = 0; p < matrix.row_length(k); ++p) EXPECT_EQ(matrix.chain(k)[p], support[p]);
  }
}

TEST(MarkerNormalEquationsTest, MatchesDenseJacobianProducts) {
  std::mt19937 rng(43);
  std::normal_distribution<double> noise(0, 0.05);
  for (int trial = 0; trial < 5; ++trial) {
    const Model model = test::RandomTreeModel(rng, 30, 2);
    KinematicsData data(model);
    ForwardKinematics(model, test::RandomPose(model, rng), &data);
    MarkerPositions targets(model.num_markers(), 3);
    std::vector<char> use(model.num_markers(), 1);
    for (int m = 0; m < model.num_markers(); ++m) {
      targets.row(m) = data.marker_in_world[m].transpose() +
                       Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
      // Some markers missing: whole subtrees of links then see none.
      if (m % 5 == 1 || (m > 40 && m < 50)) {
        use[m] = 0;
        targets.row(m).setConstant(std::numeric_limits<double>::quiet_NaN());
      }
    }
    MarkerNormalEquations normal(model);
    normal.Build(model, data, targets, use);
    Eigen::MatrixXd dense_hessian;
    Eigen::VectorXd dense_gradient;
    DenseNormalEquations(model, data, targets, use, &dense_hessian, &dense_gradient);
    const Eigen::MatrixXd tree = normal.hessian().ToDense();
    EXPECT_LT((tree - dense_hessian).cwiseAbs().maxCoeff(),
              1e-12 * std::max(1.0, dense_hessian.cwiseAbs().maxCoeff()));
    EXPECT_LT((normal.gradient() - dense_gradient).cwiseAbs().maxCoeff(), 1e-12);
    // The dense product has no entry outside the tree pattern.
    Eigen::MatrixXd pattern = Eigen::MatrixXd::Zero(model.num_dof(), model.num_dof());
    for (int k = 0; k < model.num_dof(); ++k) {
      for (int p = 0; p < normal.hessian().row_length(k); ++p) {
        pattern(k, normal.hessian().chain(k)[p]) = pattern(normal.hessian().chain(k)[p], k) = 1;
      }
    }
    EXPECT_EQ(dense_hessian.cwiseProduct((1 - pattern.array()).matrix()).cwiseAbs().maxCoeff(), 0);
  }
}

// The cost's full Hessian by central second differences along tangent
// increments (Integrate): cost(q (+) v) = cost + 2 g.v + v^T (H + S) v + ...
TEST(MarkerNormalEquationsTest, CurvatureTermCompletesTheHessian) {
  std::mt19937 rng(47);
  std::normal_distribution<double> noise(0, 0.05);
  for (int trial = 0; trial < 3; ++trial) {
    const Model model = test::RandomTreeModel(rng, 12, 2);
    const int n = model.num_dof();
    const Eigen::VectorXd q = test::RandomPose(model, rng);
    KinematicsData data(model);
    ForwardKinematics(model, q, &data);
    MarkerPositions targets(model.num_markers(), 3);
    std::vector<char> use(model.num_markers(), 1);
    for (int m = 0; m < model.num_markers(); ++m) {
      targets.row(m) = data.marker_in_world[m].transpose() +
                       Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
    }
    use[3] = 0;
    MarkerNormalEquations normal(model);
    normal.Build(model, data, targets, use, /*second_order=*/true);
    KinematicsData moved(model);
    const auto cost = [&](const Eigen::VectorXd& v) {
      ForwardKinematics(model, Integrate(model, q, v), &moved);
      double sum = 0;
      for (int m = 0; m < model.num_markers(); ++m) {
        if (use[m]) {
          sum += model.marker(m).weight *
                 (moved.marker_in_world[m] - targets.row(m).transpose()).squaredNorm();
        }
      }
      return sum;
    };
    const double h = 1e-4;
    const double c0 = cost(Eigen::VectorXd::Zero(n));
    Eigen::MatrixXd numeric(n, n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j <= i; ++j) {
        Eigen::VectorXd ei = Eigen::VectorXd::Zero(n), ej = Eigen::VectorXd::Zero(n);
        ei[i] = h;
        ej[j] = h;
        const double second = i == j ? (cost(ei) + cost(-ei) - 2 * c0) / (h * h)
                                     : (cost(ei + ej) + cost(-ei - ej) - cost(ei) - cost(-ei) -
                                        cost(ej) - cost(-ej) + 2 * c0) /
                                           (2 * h * h);
        numeric(i, j) = numeric(j, i) = second / 2;
      }
    }
    const Eigen::MatrixXd gauss_newton = normal.hessian().ToDense();
    const Eigen::MatrixXd full = gauss_newton + normal.curvature().ToDense();
    const double scale = numeric.cwiseAbs().maxCoeff();
    EXPECT_LT((full - numeric).cwiseAbs().maxCoeff(), 1e-5 * scale) << "trial " << trial;
    // ... and the term matters at these residuals (else the check is empty).
    EXPECT_GT((gauss_newton - numeric).cwiseAbs().maxCoeff(), 1e-3 * scale) << "trial " << trial;
  }
}

TEST(TreeSymmetricMatrixTest, LtdlSolvesLikeDenseLdlt) {
  std::mt19937 rng(47);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (int trial = 0; trial < 5; ++trial) {
    const Model model = test::RandomTreeModel(rng, 30, 2);
    KinematicsData data(model);
    ForwardKinematics(model, test::RandomPose(model, rng), &data);
    MarkerPositions targets(model.num_markers(), 3);
    for (int m = 0; m < model.num_markers(); ++m) targets.row(m).setZero();
    // Fewer markers than DOF on some links: positive definite only with the
    // added diagonal, like the solver's priors.
    // Later links see no marker at all.
    std::vector<char> use(model.num_markers(), 0);
    for (int m = 0; m < model.num_markers(); m += 2) use[m] = model.marker(m).link < 15;
    MarkerNormalEquations normal(model);
    normal.Build(model, data, targets, use);
    TreeSymmetricMatrix matrix = normal.hessian();
    for (int k = 0; k < matrix.size(); ++k) matrix.diagonal(k) += 1e-6 * (1 + k % 3);
    const Eigen::MatrixXd dense = matrix.ToDense();
    Eigen::VectorXd b(matrix.size());
    for (int k = 0; k < b.size(); ++k) b[k] = uniform(rng);
    const Eigen::VectorXd expected = dense.ldlt().solve(b);
    // Declared leading zeros: rows of DOF that no used marker sees hold only
    // their diagonal here.
    TreeSymmetricMatrix declared = matrix;
    int declared_rows = 0;
    for (int k = 0; k < matrix.size(); ++k) {
      const int length = matrix.row_length(k);
      bool zero = true;
      for (int p = 0; p + 1 < length; ++p) zero &= matrix.row(k)[p] == 0;
      if (zero && length > 1) {
        declared.SetRowStart(k, length - 1);
        ++declared_rows;
      }
    }
    ASSERT_TRUE(matrix.FactorLtdl());
    Eigen::VectorXd x = b;
    matrix.SolveLtdl(x);
    EXPECT_LT((dense * x - b).norm(), 1e-8 * b.norm());
    EXPECT_LT((x - expected).norm(), 1e-6 * expected.norm());
    EXPECT_GT(declared_rows, 0);
    ASSERT_TRUE(declared.FactorLtdl());
    Eigen::VectorXd y = b;
    declared.SolveLtdl(y);
    EXPECT_LT((y - x).norm(), 1e-12 * x.norm()) << declared_rows << " rows declared";
  }
}

TEST(TreeSymmetricMatrixTest, FactorRejectsAnIndefiniteMatrix) {
  std::mt19937 rng(53);
  const Model model = test::RandomTreeModel(rng, 10, 0);
  TreeSymmetricMatrix matrix(model);
  for (int k = 0; k < matrix.size(); ++k) matrix.diagonal(k) = 1;
  matrix.diagonal(matrix.size() / 2) = -1;
  EXPECT_FALSE(matrix.FactorLtdl());
  TreeSymmetricMatrix identity(model);
  for (int k = 0; k < identity.size(); ++k) identity.diagonal(k) = 2;
  ASSERT_TRUE(identity.FactorLtdl());
  Eigen::VectorXd x = Eigen::VectorXd::Ones(identity.size());
  identity.SolveLtdl(x);
  EXPECT_EQ(x, Eigen::VectorXd::Constant(identity.size(), 0.5));
}

}  // namespace
}  // namespace mc
