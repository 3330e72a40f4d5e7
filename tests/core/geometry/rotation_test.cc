#include "core/geometry/rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr EulerOrder kAllOrders[] = {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ,
                                     EulerOrder::kYZX, EulerOrder::kZXY, EulerOrder::kZYX};

Eigen::Vector3d RandomUnit(std::mt19937* rng) {
  std::normal_distribution<double> normal;
  Eigen::Vector3d v(normal(*rng), normal(*rng), normal(*rng));
  return v.normalized();
}

Eigen::Matrix3d RandomRotation(std::mt19937* rng) {
  std::uniform_real_distribution<double> angle(0.0, kPi);
  return Eigen::AngleAxisd(angle(*rng), RandomUnit(rng)).toRotationMatrix();
}

double MaxAbs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// Jr(w) by its power series, in long double: the reference where the closed
// form loses digits (small angles). Jr = sum_n (-K)^n / (n+1)!.
Eigen::Matrix3d RightJacobianSeries(const Eigen::Vector3d& w) {
  using Matrix3l = Eigen::Matrix<long double, 3, 3>;
  Matrix3l k = Skew(w).cast<long double>();
  Matrix3l sum = Matrix3l::Identity();
  Matrix3l term = Matrix3l::Identity();
  for (int n = 1; n < 30; ++n) {
    term = (-term * k / static_cast<long double>(n + 1)).eval();
    sum += term;
  }
  return sum.cast<double>();
}

TEST(SkewTest, IsTheCrossProduct) {
  const Eigen::Vector3d a(0.3, -1.2, 2.5);
  const Eigen::Vector3d b(-0.7, 0.4, 1.1);
  EXPECT_LT(MaxAbs(Skew(a) * b - a.cross(b)), 1e-15);
  EXPECT_LT(MaxAbs(Skew(a) + Skew(a).transpose()), 1e-15);
}

TEST(ExpSO3Test, MatchesAngleAxis) {
  std::mt19937 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d axis = RandomUnit(&rng);
    const double angle = std::uniform_real_distribution<double>(-4.0, 4.0)(rng);
    const Eigen::Matrix3d r = ExpSO3(angle * axis);
    EXPECT_LT(MaxAbs(r - Eigen::AngleAxisd(angle, axis).toRotationMatrix()), 1e-14);
    EXPECT_LT(MaxAbs(r.transpose() * r - Eigen::Matrix3d::Identity()), 1e-14);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
  }
  EXPECT_EQ(ExpSO3(Eigen::Vector3d::Zero()), Eigen::Matrix3d::Identity());
}

TEST(ExpSO3Test, LogRoundTripsRandomVectors) {
  std::mt19937 rng(2);
  for (int i = 0; i < 500; ++i) {
    const double angle = std::uniform_real_distribution<double>(0.0, kPi - 1e-3)(rng);
    const Eigen::Vector3d w = angle * RandomUnit(&rng);
    EXPECT_LT(MaxAbs(LogSO3(ExpSO3(w)) - w), 1e-13) << w.transpose();
  }
}

TEST(ExpSO3Test, LogRoundTripsNearZero) {
  std::mt19937 rng(3);
  // Both sides of the series threshold (|w| = 1e-5) and far below it.
  for (double angle : {0.0, 1e-300, 1e-15, 1e-12, 1e-8, 1e-6, 9.99e-6, 1e-5, 1.001e-5, 1e-4}) {
    const Eigen::Vector3d w = angle * RandomUnit(&rng);
    const Eigen::Matrix3d r = ExpSO3(w);
    EXPECT_LT(MaxAbs(r - Eigen::AngleAxisd(angle, w.normalized()).toRotationMatrix()), 2.3e-16)
        << angle;
    // Relative accuracy of the vector itself, not just of the matrix.
    EXPECT_LE((LogSO3(r) - w).norm(), 1e-10 * angle + 1e-300) << angle;
  }
}

TEST(ExpSO3Test, LogRoundTripsNearPi) {
  std::mt19937 rng(4);
  for (double gap : {1e-3, 1e-6, 1e-9}) {
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d w = (kPi - gap) * RandomUnit(&rng);
      const Eigen::Vector3d log = LogSO3(ExpSO3(w));
      EXPECT_LT((log - w).norm(), 1e-7) << "gap " << gap;
      EXPECT_LE(log.norm(), kPi);
    }
  }
  // At exactly pi the axis sign is free; the rotation must still come back.
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d axis = RandomUnit(&rng);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(kPi, axis).toRotationMatrix();
    const Eigen::Vector3d log = LogSO3(r);
    EXPECT_NEAR(log.norm(), kPi, 1e-7);
    EXPECT_NEAR(std::abs(log.normalized().dot(axis)), 1.0, 1e-12);
    EXPECT_LT(MaxAbs(ExpSO3(log) - r), 1e-12);
  }
}

TEST(ExpSO3Test, LogNormIsInZeroPi) {
  std::mt19937 rng(5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d w =
        std::uniform_real_distribution<double>(-10, 10)(rng) * RandomUnit(&rng);
    const Eigen::Vector3d log = LogSO3(ExpSO3(w));
    EXPECT_LE(log.norm(), kPi + 1e-15);
    EXPECT_LT(MaxAbs(ExpSO3(log) - ExpSO3(w)), 1e-13);
  }
}

// Column i of Jr: d/dh Log(Exp(w)^T Exp(w + h e_i)) at h = 0.
Eigen::Matrix3d NumericalRightJacobian(const Eigen::Vector3d& w, double h) {
  const Eigen::Matrix3d r_inverse = ExpSO3(w).transpose();
  Eigen::Matrix3d jacobian;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d dw = h * Eigen::Vector3d::Unit(i);
    jacobian.col(i) =
        (LogSO3(r_inverse * ExpSO3(w + dw)) - LogSO3(r_inverse * ExpSO3(w - dw))) / (2 * h);
  }
  return jacobian;
}

TEST(RightJacobianTest, MatchesNumericalDerivative) {
  std::mt19937 rng(6);
  std::vector<double> angles = {0.0, 1e-7, 1e-5, 0.1, 1.0, 2.0, 3.0};
  for (int i = 0; i < 30; ++i) angles.push_back(std::uniform_real_distribution<double>(0, 3)(rng));
  for (double angle : angles) {
    const Eigen::Vector3d w = angle * RandomUnit(&rng);
    const Eigen::Matrix3d numerical = NumericalRightJacobian(w, 1e-6);
    EXPECT_LT(MaxAbs(RightJacobianSO3(w) - numerical), 1e-8) << "angle " << angle;
  }
}

TEST(RightJacobianTest, ExpOfSumIsProductToFirstOrder) {
  std::mt19937 rng(7);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d w = std::uniform_real_distribution<double>(0, 3)(rng) * RandomUnit(&rng);
    const Eigen::Vector3d dw = 1e-5 * RandomUnit(&rng);
    const Eigen::Matrix3d exact = ExpSO3(w + dw);
    const Eigen::Matrix3d linear = ExpSO3(w) * ExpSO3(RightJacobianSO3(w) * dw);
    // The first-order error is gone; what is left is O(|dw|^2) ~ 1e-10.
    const double linear_error = MaxAbs(exact - linear);
    EXPECT_LT(linear_error, 1e-9);
    // Without Jr the error is first order, O(|w| |dw|): the test can tell.
    if (w.norm() > 0.5) {
      EXPECT_GT(MaxAbs(exact - ExpSO3(w) * ExpSO3(dw)), 100 * linear_error);
    }
  }
}

TEST(RightJacobianTest, AccurateAroundTheSeriesThreshold) {
  std::mt19937 rng(8);
  for (double angle : {1e-9, 1e-6, 9.9e-6, 1e-5, 1.01e-5, 3e-5, 1e-4, 1e-3, 1e-2}) {
    const Eigen::Vector3d w = angle * RandomUnit(&rng);
    EXPECT_LT(MaxAbs(RightJacobianSO3(w) - RightJacobianSeries(w)), 2e-16) << angle;
  }
}

TEST(RightJacobianTest, InverseIsTheInverse) {
  std::mt19937 rng(9);
  std::vector<double> angles = {0.0, 1e-9, 1e-5, 1.001e-5, 1e-3, 1.0, 2.5, kPi - 0.05};
  for (int i = 0; i < 50; ++i) angles.push_back(std::uniform_real_distribution<double>(0, 3)(rng));
  for (double angle : angles) {
    const Eigen::Vector3d w = angle * RandomUnit(&rng);
    const Eigen::Matrix3d product = RightJacobianInverseSO3(w) * RightJacobianSO3(w);
    EXPECT_LT(MaxAbs(product - Eigen::Matrix3d::Identity()), 1e-12) << "angle " << angle;
  }
}

TEST(EulerTest, ParseAndPrintOrders) {
  EulerOrder order;
  ASSERT_TRUE(ParseEulerOrder("zxy", &order));
  EXPECT_EQ(order, EulerOrder::kZXY);
  ASSERT_TRUE(ParseEulerOrder("YzX", &order));
  EXPECT_EQ(order, EulerOrder::kYZX);
  for (EulerOrder o : kAllOrders) {
    ASSERT_TRUE(ParseEulerOrder(ToString(o), &order));
    EXPECT_EQ(order, o);
  }
  order = EulerOrder::kXYZ;
  for (const char* bad : {"", "XY", "XYX", "ZXYZ", "ABC", "X Y Z", "zxy "}) {
    EXPECT_FALSE(ParseEulerOrder(bad, &order)) << bad;
  }
  EXPECT_EQ(order, EulerOrder::kXYZ);  // untouched by failures
  EXPECT_EQ(ToString(EulerOrder::kZXY), "ZXY");
  EXPECT_EQ(EulerAxis(EulerOrder::kZXY, 0), 2);
  EXPECT_EQ(EulerAxis(EulerOrder::kZXY, 1), 0);
  EXPECT_EQ(EulerAxis(EulerOrder::kZXY, 2), 1);
  EXPECT_EQ(EulerAxis(EulerOrder::kYZX, 0), 1);
  EXPECT_EQ(EulerAxis(EulerOrder::kYZX, 2), 0);
}

TEST(EulerTest, BvhZxyByHand) {
  // BVH "Zrotation Xrotation Yrotation" is R = Rz(a) Rx(b) Ry(c) = kZXY.
  // Rz(90) Rx(90): x -> y, y -> z (Rx takes y to z, Rz keeps z), z -> x
  // (Rx takes z to -y, Rz takes -y to x).
  Eigen::Matrix3d expected;
  expected << 0, 0, 1,  //
      1, 0, 0,          //
      0, 1, 0;
  EXPECT_LT(MaxAbs(EulerToMatrix({kPi / 2, kPi / 2, 0}, EulerOrder::kZXY) - expected), 1e-15);
  // Adding Ry(90) on the right: x -> Rz Rx (-z) = -x, y -> z, z -> Rz Rx x = y.
  expected << -1, 0, 0,  //
      0, 0, 1,           //
      0, 1, 0;
  EXPECT_LT(MaxAbs(EulerToMatrix({kPi / 2, kPi / 2, kPi / 2}, EulerOrder::kZXY) - expected), 1e-15);
  // The same angles in another order give another rotation: Rx(90) Rz(90) takes x to z.
  const Eigen::Matrix3d xzy = EulerToMatrix({kPi / 2, kPi / 2, 0}, EulerOrder::kXZY);
  EXPECT_LT((xzy * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
}

TEST(EulerTest, ToMatrixIsTheProductInTheNamedOrder) {
  const Eigen::Vector3d angles(0.3, -1.1, 2.4);
  auto r = [](int axis, double angle) {
    return Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
  };
  const double a = angles[0], b = angles[1], c = angles[2];
  EXPECT_LT(MaxAbs(EulerToMatrix(angles, EulerOrder::kXYZ) - r(0, a) * r(1, b) * r(2, c)), 1e-15);
  EXPECT_LT(MaxAbs(EulerToMatrix(angles, EulerOrder::kXZY) - r(0, a) * r(2, b) * r(1, c)), 1e-15);
  EXPECT_LT(MaxAbs(EulerToMatrix(angles, EulerOrder::kYXZ) - r(1, a) * r(0, b) * r(2, c)), 1e-15);
  EXPECT_LT(MaxAbs(EulerToMatrix(angles, EulerOrder::kYZX) - r(1, a) * r(2, b) * r(0, c)), 1e-15);
  EXPECT_LT(MaxAbs(EulerToMatrix(angles, EulerOrder::kZXY) - r(2, a) * r(0, b) * r(1, c)), 1e-15);
  EXPECT_LT(MaxAbs(EulerToMatrix(angles, EulerOrder::kZYX) - r(2, a) * r(1, b) * r(0, c)), 1e-15);
}

TEST(EulerTest, EveryOrderRoundTripsRandomMatricesInPrincipalRanges) {
  std::mt19937 rng(10);
  for (EulerOrder order : kAllOrders) {
    for (int i = 0; i < 500; ++i) {
      const Eigen::Matrix3d r = RandomRotation(&rng);
      const Eigen::Vector3d angles = MatrixToEuler(r, order);
      EXPECT_LT(MaxAbs(EulerToMatrix(angles, order) - r), 1e-13) << ToString(order);
      EXPECT_LE(std::abs(angles[1]), kPi / 2) << ToString(order);
      for (int j : {0, 2}) {
        EXPECT_GT(angles[j], -kPi) << ToString(order);
        EXPECT_LE(angles[j], kPi) << ToString(order);
      }
    }
  }
}

TEST(EulerTest, PrincipalAnglesComeBackUnchanged) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> outer(-kPi + 1e-6, kPi);
  std::uniform_real_distribution<double> middle(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  for (EulerOrder order : kAllOrders) {
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d angles(outer(rng), middle(rng), outer(rng));
      const Eigen::Vector3d back = MatrixToEuler(EulerToMatrix(angles, order), order);
      EXPECT_LT(MaxAbs(back - angles), 1e-10) << ToString(order) << ": " << angles.transpose();
    }
  }
}

TEST(EulerTest, GimbalLockStillRoundTripsTheMatrix) {
  for (EulerOrder order : kAllOrders) {
    for (double middle : {kPi / 2, -kPi / 2}) {
      const Eigen::Matrix3d r = EulerToMatrix({0.4, middle, -1.3}, order);
      const Eigen::Vector3d angles = MatrixToEuler(r, order);
      EXPECT_LT(MaxAbs(EulerToMatrix(angles, order) - r), 1e-12) << ToString(order);
    }
  }
}

TEST(EulerTest, NearUnwrapsAcrossPlusMinusPi) {
  for (EulerOrder order : kAllOrders) {
    // The first and last angles sweep through +pi and on to -pi and beyond.
    Eigen::Vector3d previous(2.9, 0.3, -2.9);
    for (int frame = 0; frame <= 100; ++frame) {
      const Eigen::Vector3d truth(2.9 + 0.01 * frame, 0.3, -2.9 - 0.012 * frame);
      const Eigen::Vector3d angles =
          MatrixToEulerNear(EulerToMatrix(truth, order), order, previous);
      ASSERT_LT(MaxAbs(angles - truth), 1e-10) << ToString(order) << " frame " << frame;
      previous = angles;
    }
    // The principal solution jumps by 2 pi there; Near does not.
    EXPECT_GT(previous[0], kPi);
    EXPECT_LT(previous[2], -kPi);
  }
}

TEST(EulerTest, NearFollowsTheMiddleAnglePastHalfPi) {
  for (EulerOrder order : kAllOrders) {
    Eigen::Vector3d previous(0.5, 1.3, -0.4);
    bool principal_switched = false;
    for (int frame = 0; frame <= 60; ++frame) {
      // Avoids the exact gimbal lock at pi/2, where the outer angles are not unique.
      const Eigen::Vector3d truth(0.5 + 0.005 * frame, 1.3 + 0.0101 * frame, -0.4 + 0.003 * frame);
      const Eigen::Matrix3d r = EulerToMatrix(truth, order);
      const Eigen::Vector3d angles = MatrixToEulerNear(r, order, previous);
      ASSERT_LT(MaxAbs(angles - truth), 1e-9) << ToString(order) << " frame " << frame;
      if (truth[1] > kPi / 2) {
        // The principal solution is the other branch (a + pi, pi - b, c + pi).
        const Eigen::Vector3d principal = MatrixToEuler(r, order);
        EXPECT_NEAR(principal[1], kPi - truth[1], 1e-9);
        principal_switched = true;
      }
      previous = angles;
    }
    EXPECT_TRUE(principal_switched);
  }
}

TEST(EulerTest, NearChoosesTheBranchClosestToPrevious) {
  const Eigen::Vector3d angles(0.2, 0.4, -0.7);
  const Eigen::Vector3d other(0.2 + kPi, kPi - 0.4, -0.7 + kPi);
  for (EulerOrder order : kAllOrders) {
    const Eigen::Matrix3d r = EulerToMatrix(angles, order);
    ASSERT_LT(MaxAbs(EulerToMatrix(other, order) - r), 1e-14);
    EXPECT_LT(MaxAbs(MatrixToEulerNear(r, order, angles + Eigen::Vector3d::Constant(0.1)) - angles),
              1e-12);
    EXPECT_LT(MaxAbs(MatrixToEulerNear(r, order, other - Eigen::Vector3d::Constant(0.1)) - other),
              1e-12);
    // Whole turns of each angle are kept as well.
    const Eigen::Vector3d turned = other + Eigen::Vector3d(2 * kPi, -4 * kPi, 0);
    EXPECT_LT(MaxAbs(MatrixToEulerNear(r, order, turned) - turned), 1e-12);
  }
}

TEST(WrapAngleTest, WrapsIntoHalfOpenRange) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.5), 0.5);
  EXPECT_DOUBLE_EQ(WrapAngle(-0.5), -0.5);
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(3 * kPi), kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(7.0), 7.0 - 2 * kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(-7.0), -7.0 + 2 * kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(100.0), 100.0 - 32 * kPi, 1e-13);
}

TEST(NearestRotation, CleansARoundedRotationAndAveragesRotations) {
  const Eigen::Matrix3d r = ExpSO3(Eigen::Vector3d(0.3, -1.2, 0.7));
  Eigen::Matrix3d rounded = r;
  rounded(0, 1) += 1e-7;
  rounded(2, 0) -= 2e-7;
  const Eigen::Matrix3d cleaned = NearestRotation(rounded);
  EXPECT_LT((cleaned.transpose() * cleaned - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_NEAR(cleaned.determinant(), 1.0, 1e-14);
  EXPECT_LT((cleaned - r).norm(), 3e-7);
  // The chordal mean of rotations about one axis by +-a is the rotation by 0.
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2) / 3;
  EXPECT_LT(
      (NearestRotation(ExpSO3(0.4 * axis) + ExpSO3(-0.4 * axis)) - Eigen::Matrix3d::Identity())
          .norm(),
      1e-14);
  // A reflection's nearest rotation has det +1.
  const Eigen::Matrix3d mirrored = r * Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_NEAR(NearestRotation(mirrored).determinant(), 1.0, 1e-14);
}

}  // namespace
}  // namespace mc
