#include "core/geometry/rigid3.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "core/geometry/rigid_fit.h"
#include "core/geometry/rotation.h"

namespace mc {
namespace {

Rigid3d RandomRigid(std::mt19937* rng) {
  std::normal_distribution<double> normal;
  const Eigen::Vector3d w(normal(*rng), normal(*rng), normal(*rng));
  const Eigen::Vector3d t(normal(*rng), normal(*rng), normal(*rng));
  return Rigid3d(ExpSO3(w), t);
}

Eigen::Vector3d RandomPoint(std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 2.0);
  return Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng));
}

TEST(Rigid3dTest, DefaultIsIdentity) {
  const Rigid3d identity;
  const Eigen::Vector3d x(1.5, -2.0, 0.25);
  EXPECT_EQ(identity * x, x);
  EXPECT_EQ(identity.RotationMatrix(), Eigen::Matrix3d::Identity());
}

TEST(Rigid3dTest, AppliesRotationThenTranslation) {
  // A quarter turn about z, then up 2 m: x_in_b = R x_in_a + t.
  const Rigid3d b_from_a(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
                         Eigen::Vector3d(0, 0, 2));
  EXPECT_LT((b_from_a * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, 1, 2)).norm(), 1e-15);
  EXPECT_LT((b_from_a * Eigen::Vector3d(0, 1, 1) - Eigen::Vector3d(-1, 0, 3)).norm(), 1e-15);
}

TEST(Rigid3dTest, CompositionChainsFrames) {
  std::mt19937 rng(1);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d c_from_b = RandomRigid(&rng);
    const Rigid3d b_from_a = RandomRigid(&rng);
    const Eigen::Vector3d x_in_a = RandomPoint(&rng);
    const Rigid3d c_from_a = c_from_b * b_from_a;
    EXPECT_LT((c_from_a * x_in_a - c_from_b * (b_from_a * x_in_a)).norm(), 1e-13);
    EXPECT_LT((c_from_a.RotationMatrix() - c_from_b.RotationMatrix() * b_from_a.RotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-14);
  }
}

TEST(Rigid3dTest, CompositionIsAssociative) {
  std::mt19937 rng(2);
  const Rigid3d a = RandomRigid(&rng), b = RandomRigid(&rng), c = RandomRigid(&rng);
  const Eigen::Vector3d x = RandomPoint(&rng);
  EXPECT_LT((((a * b) * c) * x - (a * (b * c)) * x).norm(), 1e-13);
}

TEST(Rigid3dTest, InverseUndoesTheTransform) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d b_from_a = RandomRigid(&rng);
    const Rigid3d a_from_b = b_from_a.Inverse();
    const Eigen::Vector3d x = RandomPoint(&rng);
    EXPECT_LT((a_from_b * (b_from_a * x) - x).norm(), 1e-13);
    EXPECT_LT((b_from_a * (a_from_b * x) - x).norm(), 1e-13);
    const Rigid3d identity = b_from_a * a_from_b;
    EXPECT_LT(identity.translation.norm(), 1e-14);
    EXPECT_LT((identity.RotationMatrix() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
              1e-14);
    EXPECT_LT((a_from_b.Inverse() * x - b_from_a * x).norm(), 1e-13);
  }
}

TEST(Rigid3dTest, ToMatrixActsOnHomogeneousPoints) {
  std::mt19937 rng(4);
  for (int i = 0; i < 20; ++i) {
    const Rigid3d b_from_a = RandomRigid(&rng);
    const Eigen::Vector3d x = RandomPoint(&rng);
    const Eigen::Matrix<double, 3, 4> m = b_from_a.ToMatrix();
    EXPECT_LT((m * x.homogeneous() - b_from_a * x).norm(), 1e-13);
    EXPECT_EQ(m.col(3), b_from_a.translation);
    EXPECT_LT((m.leftCols<3>() - b_from_a.RotationMatrix()).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(Rigid3dTest, MatrixAndQuaternionConstructorsAgree) {
  const Eigen::Matrix3d r = ExpSO3(Eigen::Vector3d(0.3, -2.0, 1.1));
  const Eigen::Vector3d t(0.1, 0.2, 0.3);
  const Rigid3d from_matrix(r, t);
  const Rigid3d from_quaternion(Eigen::Quaterniond(r), t);
  const Eigen::Vector3d x(-1, 4, 2);
  EXPECT_LT((from_matrix * x - from_quaternion * x).norm(), 1e-14);
  EXPECT_LT((from_matrix * x - (r * x + t)).norm(), 1e-14);
}

std::vector<Eigen::Vector3d> RandomPoints(int n, std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 0.5);
  std::vector<Eigen::Vector3d> points(n);
  for (Eigen::Vector3d& p : points) p = Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng));
  return points;
}

TEST(FitRigid, RecoversAnExactMotion) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d rotation = ExpSO3(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    const Eigen::Vector3d translation(normal(rng), normal(rng), normal(rng));
    const std::vector<Eigen::Vector3d> source = RandomPoints(3 + trial, &rng);
    std::vector<Eigen::Vector3d> target;
    for (const Eigen::Vector3d& p : source) target.push_back(rotation * p + translation);
    const std::optional<RigidFit> fit = FitRigid(source, target);
    ASSERT_TRUE(fit.has_value());
    EXPECT_LT((fit->rotation - rotation).norm(), 1e-12);
    EXPECT_LT((fit->translation - translation).norm(), 1e-12);
    EXPECT_NEAR(fit->rotation.determinant(), 1.0, 1e-14);
    EXPECT_LT((fit->ToRigid3d() * source[0] - target[0]).norm(), 1e-12);
  }
}

// With noise and with a mirrored target (whose best orthogonal map is a
// reflection) it agrees with Eigen's Umeyama (without scale), which also
// returns a proper rotation.
TEST(FitRigid, AgreesWithEigenUmeyamaOnNoisyAndMirroredPoints) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 4 + trial;
    const std::vector<Eigen::Vector3d> source = RandomPoints(n, &rng);
    const Eigen::Matrix3d rotation = ExpSO3(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    const Eigen::Matrix3d mirror = trial % 2
                                       ? Eigen::Vector3d(1, 1, -1).asDiagonal().toDenseMatrix()
                                       : Eigen::Matrix3d::Identity();
    std::vector<Eigen::Vector3d> target;
    Eigen::Matrix3Xd a(3, n), b(3, n);
    for (int i = 0; i < n; ++i) {
      target.push_back(rotation * mirror * source[i] +
                       0.01 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
      a.col(i) = source[i];
      b.col(i) = target[i];
    }
    const std::optional<RigidFit> fit = FitRigid(source, target);
    ASSERT_TRUE(fit.has_value());
    const Eigen::Matrix4d umeyama = Eigen::umeyama(a, b, false);
    EXPECT_LT((fit->rotation - umeyama.topLeftCorner<3, 3>()).norm(), 1e-12) << trial;
    EXPECT_LT((fit->translation - umeyama.topRightCorner<3, 1>()).norm(), 1e-12) << trial;
    EXPECT_NEAR(fit->rotation.determinant(), 1.0, 1e-14);
  }
}

TEST(FitRigid, RefusesFewerThanThreeOrCollinearPoints) {
  const std::vector<Eigen::Vector3d> two = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)};
  EXPECT_FALSE(FitRigid(two, two).has_value());
  const std::vector<Eigen::Vector3d> line = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 0),
                                             Eigen::Vector3d(2, 2, 0), Eigen::Vector3d(-1, -1, 0)};
  EXPECT_FALSE(FitRigid(line, line).has_value());
  const std::vector<Eigen::Vector3d> triangle = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0),
                                                 Eigen::Vector3d(0, 1, 0)};
  EXPECT_TRUE(FitRigid(triangle, triangle).has_value());
}

}  // namespace
}  // namespace mc
