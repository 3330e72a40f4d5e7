// Coupled joint axes (model.h: an axis driven by a function of the joint's
// coordinate, like OpenSim's knee), the functions themselves, and one
// hand-computed case for every joint type.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/kinematics/coordinate_function.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/kinematics/normal_equations.h"
#include "tests/core/kinematics/test_models.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;

// gait2354's knee translations (OpenSim's knee_r, before scaling).
CoordinateFunction KneeX() {
  return CoordinateFunction::Spline({-2.0944, -1.74533, -1.39626, -1.0472, -0.698132, -0.349066,
                                     -0.174533, 0.197344, 0.337395, 0.490178, 1.52146, 2.0944},
                                    {-0.0032, 0.00179, 0.00411, 0.0041, 0.00212, -0.001, -0.0031,
                                     -0.005227, -0.005435, -0.005574, -0.005435, -0.00525},
                                    1.1);
}
CoordinateFunction KneeY() {
  return CoordinateFunction::Spline(
      {-2.0944, -1.22173, -0.523599, -0.349066, -0.174533, 0.159149, 2.0944},
      {-0.4226, -0.4082, -0.399, -0.3976, -0.3966, -0.395264, -0.396}, 1.1);
}

CoupledAxis Coupled(bool rotation, const Eigen::Vector3d& axis, CoordinateFunction f) {
  CoupledAxis coupled;
  coupled.rotation = rotation;
  coupled.axis = axis.normalized();
  coupled.function = std::move(f);
  return coupled;
}

TEST(CoordinateFunctionTest, PolynomialValueAndDerivative) {
  const CoordinateFunction f = CoordinateFunction::Polynomial({1, -2, 0.5}, 2);  // 2(1 - 2x + x²/2)
  EXPECT_DOUBLE_EQ(f.Value(3), 2 * (1 - 6 + 4.5));
  EXPECT_DOUBLE_EQ(f.Derivative(3), 2 * (-2 + 3));
  EXPECT_DOUBLE_EQ(CoordinateFunction::Polynomial({0.25}).Value(7), 0.25);
  EXPECT_DOUBLE_EQ(CoordinateFunction::Polynomial({0.25}).Derivative(7), 0);
}

TEST(CoordinateFunctionTest, SplineInterpolatesAndReproducesCubics) {
  // Forsythe-Malcolm-Moler end conditions reproduce any cubic exactly.
  std::vector<double> x = {-1, -0.3, 0.2, 0.9, 1.5, 2.6}, y;
  auto cubic = [](double t) { return 0.3 - t + 0.7 * t * t - 0.2 * t * t * t; };
  auto cubic_slope = [](double t) { return -1 + 1.4 * t - 0.6 * t * t; };
  for (double t : x) y.push_back(cubic(t));
  const CoordinateFunction f = CoordinateFunction::Spline(x, y);
  for (double t = -1; t <= 2.6; t += 0.037) {
    EXPECT_NEAR(f.Value(t), cubic(t), 1e-12) << t;
    EXPECT_NEAR(f.Derivative(t), cubic_slope(t), 1e-11) << t;
  }
  // Linear outside the knots, with the end slopes.
  EXPECT_NEAR(f.Value(3.6), cubic(2.6) + cubic_slope(2.6), 1e-11);
  EXPECT_NEAR(f.Derivative(-3), cubic_slope(-1), 1e-11);
  // Two knots: a line.
  const CoordinateFunction line = CoordinateFunction::Spline({0, 2}, {1, 5});
  EXPECT_DOUBLE_EQ(line.Value(0.5), 2);
  EXPECT_DOUBLE_EQ(line.Derivative(-4), 2);
}

TEST(CoordinateFunctionTest, SplineDerivativeMatchesDifferencesAndKnots) {
  const CoordinateFunction f = KneeX();
  for (size_t i = 0; i < f.knots_x().size(); ++i) {
    EXPECT_NEAR(f.Value(f.knots_x()[i]), 1.1 * f.knots_y()[i], 1e-15);
  }
  const double h = 1e-6;
  for (double t = -2.5; t < 2.5; t += 0.0931) {
    EXPECT_NEAR(f.Derivative(t), (f.Value(t + h) - f.Value(t - h)) / (2 * h), 1e-7) << t;
  }
}

TEST(CoordinateFunctionTest, RejectsBadKnots) {
  EXPECT_THROW(CoordinateFunction::Spline({0}, {1}), std::invalid_argument);
  EXPECT_THROW(CoordinateFunction::Spline({0, 1}, {1}), std::invalid_argument);
  EXPECT_THROW(CoordinateFunction::Spline({0, 0}, {1, 2}), std::invalid_argument);
  EXPECT_THROW(CoordinateFunction::Spline({0, NAN}, {1, 2}), std::invalid_argument);
}

// One hand-computed pose per joint type: a point 0.5 m along the link's x.
TEST(JointKinematicsTest, EveryJointTypeByHand) {
  const Eigen::Vector3d offset(0.1, 0.2, 0.3), point(0.5, 0, 0);
  auto fk = [&](Link link, const Eigen::VectorXd& q) {
    Model model;
    model.AddLink(std::move(link));
    Marker marker;
    marker.name = "m";
    marker.link = 0;
    marker.marker_in_link = point;
    model.AddMarker(marker);
    KinematicsData data(model);
    ForwardKinematics(model, q, &data);
    return Eigen::Vector3d(data.marker_in_world[0]);
  };
  const double a = kPi / 2;
  // hinge about z by 90°: x -> y
  Eigen::VectorXd q1(1);
  q1 << a;
  EXPECT_TRUE(fk(test::MakeLink("h", -1, JointType::kHinge, offset), q1)
                  .isApprox(offset + Eigen::Vector3d(0, 0.5, 0), 1e-12));
  // slider along y by 0.25
  q1 << 0.25;
  EXPECT_TRUE(fk(test::MakeLink("s", -1, JointType::kSlider, offset, Eigen::Vector3d::UnitY()), q1)
                  .isApprox(offset + Eigen::Vector3d(0.5, 0.25, 0), 1e-12));
  // fixed
  EXPECT_TRUE(fk(test::MakeLink("f", -1, JointType::kFixed, offset), Eigen::VectorXd(0))
                  .isApprox(offset + point, 1e-12));
  // ball: rotation vector (0, 0, pi/2)
  Eigen::VectorXd q3(3);
  q3 << 0, 0, a;
  EXPECT_TRUE(fk(test::MakeLink("b", -1, JointType::kBall, offset), q3)
                  .isApprox(offset + Eigen::Vector3d(0, 0.5, 0), 1e-12));
  // universal z then x: Rz(90°) Rx(90°) x = Rz(90°) x = y
  Eigen::VectorXd q2(2);
  q2 << a, a;
  Link universal = test::MakeLink("u", -1, JointType::kUniversal, offset);
  EXPECT_TRUE(fk(universal, q2).isApprox(offset + Eigen::Vector3d(0, 0.5, 0), 1e-12));
  // universal x then z: Rx(90°) Rz(90°) x = Rx(90°) y = z
  universal.joint.axis = Eigen::Vector3d::UnitX();
  universal.joint.axis2 = Eigen::Vector3d::UnitZ();
  EXPECT_TRUE(fk(universal, q2).isApprox(offset + Eigen::Vector3d(0, 0, 0.5), 1e-12));
  // free: translation (1, 2, 3) then rotation vector (pi/2, 0, 0): x stays x
  Eigen::VectorXd q6(6);
  q6 << 1, 2, 3, a, 0, 0;
  EXPECT_TRUE(fk(test::MakeLink("r", -1, JointType::kFree, offset), q6)
                  .isApprox(offset + Eigen::Vector3d(1.5, 2, 3), 1e-12));
  // coupled hinge (the knee): translate by (0.1 q, 2 q) in the joint frame, then turn
  Link knee = test::MakeLink("k", -1, JointType::kHinge, offset);
  knee.joint.coupled_before = {
      Coupled(false, Eigen::Vector3d::UnitX(), CoordinateFunction::Polynomial({0, 0.1})),
      Coupled(false, Eigen::Vector3d::UnitY(), CoordinateFunction::Polynomial({0, 2}))};
  q1 << a;
  EXPECT_TRUE(fk(knee, q1).isApprox(
      offset + Eigen::Vector3d(0.1 * a, 2 * a, 0) + Eigen::Vector3d(0, 0.5, 0), 1e-12));
  // coupled after: turn about z by q, then about the turned x by q (= Rz Rx)
  knee.joint.coupled_before.clear();
  knee.joint.coupled_after = {
      Coupled(true, Eigen::Vector3d::UnitX(), CoordinateFunction::Polynomial({0, 1}))};
  const Eigen::Vector3d y_point = Eigen::Vector3d(0, 0.5, 0);
  Model model;
  model.AddLink(knee);
  Marker marker;
  marker.name = "m";
  marker.link = 0;
  marker.marker_in_link = y_point;  // Rz(90°) Rx(90°) y = Rz(90°) z = z
  model.AddMarker(marker);
  KinematicsData data(model);
  ForwardKinematics(model, q1, &data);
  EXPECT_TRUE(data.marker_in_world[0].isApprox(offset + Eigen::Vector3d(0, 0, 0.5), 1e-12));
}

TEST(CoupledJointTest, OnlyHingesAndSlidersTakeCoupledAxes) {
  Model model;
  Link ball = test::MakeLink("b", -1, JointType::kBall);
  ball.joint.coupled_after = {Coupled(true, Eigen::Vector3d::UnitX(), KneeX())};
  EXPECT_THROW(model.AddLink(ball), std::invalid_argument);
  Link hinge = test::MakeLink("h", -1, JointType::kHinge);
  hinge.joint.coupled_after = {Coupled(true, Eigen::Vector3d::UnitX(), KneeX())};
  hinge.joint.coupled_after[0].axis = Eigen::Vector3d(1, 1, 0);
  EXPECT_THROW(model.AddLink(hinge), std::invalid_argument);
}

// A leg: free pelvis, ball hip, a spline-coupled knee (translations before,
// a small coupled rotation after: a screw, not a plain rotation), a coupled
// slider, a hinge ankle.
Model CoupledLeg() {
  Model model;
  model.AddLink(test::MakeLink("pelvis", -1, JointType::kFree));
  model.AddLink(test::MakeLink("femur", 0, JointType::kBall, Eigen::Vector3d(-0.07, -0.07, 0.08)));
  Link knee = test::MakeLink("tibia", 1, JointType::kHinge);
  knee.joint.coupled_before = {Coupled(false, Eigen::Vector3d::UnitX(), KneeX()),
                               Coupled(false, Eigen::Vector3d::UnitY(), KneeY())};
  knee.joint.coupled_after = {Coupled(true, Eigen::Vector3d(0.2, 1, 0.1),
                                      CoordinateFunction::Polynomial({0.05, 0.3, -0.1}))};
  model.AddLink(knee);
  Link slide = test::MakeLink("shank", 2, JointType::kSlider, Eigen::Vector3d(0, -0.1, 0),
                              Eigen::Vector3d::UnitY());
  slide.joint.coupled_after = {
      Coupled(true, Eigen::Vector3d::UnitZ(), CoordinateFunction::Polynomial({0, 2}))};
  model.AddLink(slide);
  model.AddLink(test::MakeLink("talus", 3, JointType::kHinge, Eigen::Vector3d(0, -0.3, 0),
                               Eigen::Vector3d(-0.1, -0.2, 1).normalized()));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int l = 0; l < model.num_links(); ++l) {
    for (int k = 0; k < 3; ++k) {
      Marker marker;
      marker.name = model.link(l).name + std::to_string(k);
      marker.link = l;
      marker.marker_in_link = Eigen::Vector3d(u(rng), u(rng) - 0.1, u(rng));
      marker.weight = 0.5 + k;
      model.AddMarker(marker);
    }
  }
  return model;
}

TEST(CoupledJointTest, JacobianMatchesCentralDifferences) {
  const Model model = CoupledLeg();
  KinematicsData data(model), shifted(model);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(model.num_dof(), [&] { return u(rng); });
    q[model.link(2).first_dof] = -1.6 * (u(rng) + 1) / 2;  // knee flexion in [-1.6, 0]
    ForwardKinematics(model, q, &data);
    const double h = 1e-6;
    for (int m = 0; m < model.num_markers(); ++m) {
      Jacobian3X jacobian(3, model.num_dof());
      MarkerJacobian(model, data, m, jacobian);
      const int link = model.marker(m).link;
      Jacobian3X compact(3, model.LinkSupport(link).size());
      MarkerJacobianCompact(model, data, m, compact);
      for (int k = 0; k < model.num_dof(); ++k) {
        Eigen::VectorXd step = Eigen::VectorXd::Zero(model.num_dof());
        step[k] = h;
        ForwardKinematics(model, Integrate(model, q, step), &shifted);
        const Eigen::Vector3d plus = shifted.marker_in_world[m];
        ForwardKinematics(model, Integrate(model, q, -step), &shifted);
        const Eigen::Vector3d numeric = (plus - shifted.marker_in_world[m]) / (2 * h);
        EXPECT_LT((jacobian.col(k) - numeric).norm(), 1e-8)
            << "marker " << model.marker(m).name << ", DOF " << model.dof(k).name;
      }
      for (size_t a = 0; a < model.LinkSupport(link).size(); ++a) {
        EXPECT_EQ(compact.col(a), jacobian.col(model.LinkSupport(link)[a]));
      }
    }
  }
}

TEST(CoupledJointTest, NormalEquationsMatchDenseJacobians) {
  const Model model = CoupledLeg();
  KinematicsData data(model);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(model.num_dof(), [&] { return u(rng); });
  ForwardKinematics(model, q, &data);
  MarkerPositions targets(model.num_markers(), 3);
  for (int m = 0; m < model.num_markers(); ++m) {
    targets.row(m) = (data.marker_in_world[m] + 0.02 * Eigen::Vector3d::Random()).transpose();
  }
  std::vector<char> use(model.num_markers(), 1);
  use[4] = 0;
  MarkerNormalEquations equations(model);
  equations.Build(model, data, targets, use);
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(model.num_dof(), model.num_dof());
  Eigen::VectorXd gradient = Eigen::VectorXd::Zero(model.num_dof());
  for (int m = 0; m < model.num_markers(); ++m) {
    if (!use[m]) continue;
    Jacobian3X jacobian(3, model.num_dof());
    MarkerJacobian(model, data, m, jacobian);
    const double w = model.marker(m).weight;
    hessian += w * jacobian.transpose() * jacobian;
    gradient += w * jacobian.transpose() * (data.marker_in_world[m] - targets.row(m).transpose());
  }
  EXPECT_LT((equations.hessian().ToDense() - hessian).norm(), 1e-12 * hessian.norm());
  EXPECT_LT((equations.gradient() - gradient).norm(), 1e-12 * (1 + gradient.norm()));
}

TEST(CoupledJointTest, MarkerIkRecoversAPoseOfTheCoupledLeg) {
  const Model model = CoupledLeg();
  KinematicsData data(model);
  Eigen::VectorXd truth = Eigen::VectorXd::Zero(model.num_dof());
  truth << 0.1, 0.9, -0.05, 0.1, 0.3, -0.2, 0.3, 0.1, -0.2, -1.1, 0.05, 0.25;
  ForwardKinematics(model, truth, &data);
  MarkerPositions targets(model.num_markers(), 3);
  for (int m = 0; m < model.num_markers(); ++m)
    targets.row(m) = data.marker_in_world[m].transpose();
  MarkerIkOptions options;
  options.prior_rotation_weight = 1e-12;
  options.prior_translation_weight = 1e-12;
  MarkerIkWorkspace workspace(model);
  Eigen::VectorXd q = truth;
  q.tail(6) += Eigen::VectorXd::Constant(6, 0.1);
  MarkerIkSummary summary;
  SolveMarkerIk(model, options, targets, &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
  EXPECT_LT((q - truth).cwiseAbs().maxCoeff(), 1e-5) << (q - truth).transpose();
}

}  // namespace
}  // namespace mc
