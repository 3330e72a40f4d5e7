#include "core/kinematics/kinematics.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <random>
#include <set>

#include "tests/core/kinematics/test_models.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d Rot(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

int AddMarker(Model* model, const std::string& name, int link, const Eigen::Vector3d& offset) {
  Marker marker;
  marker.name = name;
  marker.link = link;
  marker.marker_in_link = offset;
  return model->AddMarker(marker);
}

TEST(ForwardKinematicsTest, PlanarTwoLinkArm) {
  const double l1 = 0.5, l2 = 0.3;
  Model model;
  model.AddLink(test::MakeLink("upper", -1, JointType::kHinge));
  model.AddLink(test::MakeLink("lower", 0, JointType::kHinge, Eigen::Vector3d(l1, 0, 0)));
  AddMarker(&model, "tip", 1, Eigen::Vector3d(l2, 0, 0));
  KinematicsData data(model);
  const double a = 0.7, b = -1.1;
  ForwardKinematics(model, Eigen::Vector2d(a, b), &data);
  EXPECT_NEAR(
      (data.link_origin_in_world[1] - Eigen::Vector3d(l1 * std::cos(a), l1 * std::sin(a), 0))
          .norm(),
      0, 1e-15);
  const Eigen::Vector3d tip(l1 * std::cos(a) + l2 * std::cos(a + b),
                            l1 * std::sin(a) + l2 * std::sin(a + b), 0);
  EXPECT_NEAR((data.marker_in_world[0] - tip).norm(), 0, 1e-15);
  EXPECT_TRUE(data.world_from_link_rotation[1].isApprox(Rot(Eigen::Vector3d::UnitZ(), a + b)));

  // Hand-derived Jacobian of the tip: d/da and d/db.
  Jacobian3X jacobian(3, 2);
  MarkerJacobian(model, data, 0, jacobian);
  Eigen::Matrix<double, 3, 2> expected;
  expected << -l1 * std::sin(a) - l2 * std::sin(a + b), -l2 * std::sin(a + b),
      l1 * std::cos(a) + l2 * std::cos(a + b), l2 * std::cos(a + b), 0, 0;
  EXPECT_NEAR((jacobian - expected).norm(), 0, 1e-15);
}

TEST(ForwardKinematicsTest, UniversalJoint) {
  Model model;
  Link link = test::MakeLink("u", -1, JointType::kUniversal);
  link.joint.axis = Eigen::Vector3d::UnitZ();
  link.joint.axis2 = Eigen::Vector3d::UnitX();
  model.AddLink(link);
  AddMarker(&model, "m", 0, Eigen::Vector3d(0, 1, 0));
  KinematicsData data(model);
  const double a1 = 0.4, a2 = 0.9;
  ForwardKinematics(model, Eigen::Vector2d(a1, a2), &data);
  // Rz(a1) * Rx(a2) * (0, 1, 0).
  const Eigen::Vector3d expected(-std::sin(a1) * std::cos(a2), std::cos(a1) * std::cos(a2),
                                 std::sin(a2));
  EXPECT_NEAR((data.marker_in_world[0] - expected).norm(), 0, 1e-15);
  // The second axis turns with the first rotation.
  EXPECT_NEAR((data.dof_axis_in_world[1] - Eigen::Vector3d(std::cos(a1), std::sin(a1), 0)).norm(),
              0, 1e-15);
  const Rigid3d t = JointTransform(model.link(0), Eigen::Vector2d(a1, a2).data());
  EXPECT_TRUE(t.RotationMatrix().isApprox(Rot(Eigen::Vector3d::UnitZ(), a1) *
                                          Rot(Eigen::Vector3d::UnitX(), a2)));
  EXPECT_EQ(t.translation, Eigen::Vector3d::Zero());
}

TEST(ForwardKinematicsTest, SliderUnderAHinge) {
  Model model;
  model.AddLink(test::MakeLink("base", -1, JointType::kHinge, Eigen::Vector3d(1, 2, 3)));
  model.AddLink(test::MakeLink("rail", 0, JointType::kSlider, Eigen::Vector3d(0.5, 0, 0),
                               Eigen::Vector3d::UnitX()));
  AddMarker(&model, "m", 1, Eigen::Vector3d(0, 0, 0.1));
  KinematicsData data(model);
  ForwardKinematics(model, Eigen::Vector2d(kPi / 2, 0.25), &data);
  // The base turns x onto y: the rail slides along world y from (1, 2.5, 3).
  EXPECT_NEAR((data.link_origin_in_world[1] - Eigen::Vector3d(1, 2.75, 3)).norm(), 0, 1e-15);
  EXPECT_NEAR((data.marker_in_world[0] - Eigen::Vector3d(1, 2.75, 3.1)).norm(), 0, 1e-15);
  EXPECT_NEAR((data.dof_axis_in_world[1] - Eigen::Vector3d::UnitY()).norm(), 0, 1e-15);
  const Rigid3d t = JointTransform(model.link(1), std::vector<double>{0.25}.data());
  EXPECT_EQ(t.translation, Eigen::Vector3d(0.25, 0, 0));
}

TEST(ForwardKinematicsTest, FreeRootTranslationAndRotationVector) {
  Model model;
  model.AddLink(test::MakeLink("root", -1, JointType::kFree));
  AddMarker(&model, "m", 0, Eigen::Vector3d(1, 0, 0));
  KinematicsData data(model);
  Eigen::VectorXd q(6);
  q << 1, 2, 3, 0, 0, kPi / 2;
  ForwardKinematics(model, q, &data);
  EXPECT_NEAR((data.link_origin_in_world[0] - Eigen::Vector3d(1, 2, 3)).norm(), 0, 1e-15);
  EXPECT_NEAR((data.marker_in_world[0] - Eigen::Vector3d(1, 3, 3)).norm(), 0, 1e-15);

  // A general rotation vector: Exp(r) is the rotation by |r| about r / |r|.
  const Eigen::Vector3d r(0.3, -0.8, 0.5);
  q.tail<3>() = r;
  ForwardKinematics(model, q, &data);
  const Eigen::Vector3d expected =
      Eigen::Vector3d(1, 2, 3) + Rot(r, r.norm()) * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR((data.marker_in_world[0] - expected).norm(), 0, 1e-15);
}

TEST(ForwardKinematicsTest, RotatedJointFrame) {
  Model model;
  Link root = test::MakeLink("root", -1, JointType::kFixed, Eigen::Vector3d(0, 0, 1));
  root.parent_from_joint.rotation = Eigen::Quaterniond(Rot(Eigen::Vector3d::UnitZ(), kPi / 2));
  model.AddLink(root);
  Link child = test::MakeLink("child", 0, JointType::kHinge, Eigen::Vector3d(1, 0, 0));
  child.parent_from_joint.rotation = Eigen::Quaterniond(Rot(Eigen::Vector3d::UnitX(), kPi / 2));
  model.AddLink(child);
  AddMarker(&model, "m", 1, Eigen::Vector3d(1, 0, 0));
  KinematicsData data(model);
  const double angle = 0.3;
  Eigen::VectorXd q(1);
  q << angle;
  ForwardKinematics(model, q, &data);
  // Child origin: (0,0,1) + Rz90 (1,0,0) = (0,1,1). The marker: Rz90 Rx90 Rz(a) (1,0,0)
  // = Rz90 Rx90 (c, s, 0) = Rz90 (c, 0, s) = (0, c, s).
  EXPECT_NEAR((data.link_origin_in_world[1] - Eigen::Vector3d(0, 1, 1)).norm(), 0, 1e-15);
  EXPECT_NEAR(
      (data.marker_in_world[0] - Eigen::Vector3d(0, 1 + std::cos(angle), 1 + std::sin(angle)))
          .norm(),
      0, 1e-15);
  // The hinge's z axis ends up along world x.
  EXPECT_NEAR((data.dof_axis_in_world[0] - Eigen::Vector3d::UnitX()).norm(), 0, 1e-15);
  EXPECT_TRUE(
      LinkLocalRotation(model, 1, q)
          .isApprox(Rot(Eigen::Vector3d::UnitX(), kPi / 2) * Rot(Eigen::Vector3d::UnitZ(), angle)));
}

TEST(ForwardKinematicsTest, ComposesJointTransformsOnARandomTree) {
  std::mt19937 rng(7);
  const Model model = test::RandomTreeModel(rng, 25, 2);
  KinematicsData data(model);
  const Eigen::VectorXd q = test::RandomPose(model, rng);
  ForwardKinematics(model, q, &data);
  std::vector<Rigid3d> world_from_link(model.num_links());
  for (int i = 0; i < model.num_links(); ++i) {
    const Link& link = model.link(i);
    const Rigid3d parent = link.parent >= 0 ? world_from_link[link.parent] : Rigid3d();
    world_from_link[i] =
        parent * link.parent_from_joint * JointTransform(link, q.data() + link.first_dof);
    EXPECT_TRUE(
        data.world_from_link_rotation[i].isApprox(world_from_link[i].RotationMatrix(), 1e-12));
    EXPECT_NEAR((data.link_origin_in_world[i] - world_from_link[i].translation).norm(), 0, 1e-12);
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    const Marker& marker = model.marker(m);
    EXPECT_NEAR(
        (data.marker_in_world[m] - world_from_link[marker.link] * marker.marker_in_link).norm(), 0,
        1e-12);
  }
}

// Central differences of a world point through Integrate (the tangent space).
template <typename PointFn>
Jacobian3X NumericJacobian(const Model& model, const Eigen::VectorXd& q, PointFn point) {
  const double h = 1e-6;
  KinematicsData data(model);
  Jacobian3X jacobian(3, model.num_dof());
  for (int k = 0; k < model.num_dof(); ++k) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(model.num_dof());
    v[k] = h;
    ForwardKinematics(model, Integrate(model, q, v), &data);
    const Eigen::Vector3d plus = point(data);
    ForwardKinematics(model, Integrate(model, q, -v), &data);
    const Eigen::Vector3d minus = point(data);
    jacobian.col(k) = (plus - minus) / (2 * h);
  }
  return jacobian;
}

void ExpectJacobiansMatchNumeric(const Model& model, const Eigen::VectorXd& q) {
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  Jacobian3X full(3, model.num_dof());
  Jacobian3X compact(3, model.num_dof());
  for (int m = 0; m < model.num_markers(); ++m) {
    const int link = model.marker(m).link;
    const std::vector<int>& support = model.LinkSupport(link);
    MarkerJacobian(model, data, m, full);
    const Jacobian3X numeric =
        NumericJacobian(model, q, [m](const KinematicsData& d) { return d.marker_in_world[m]; });
    EXPECT_LT((full - numeric).cwiseAbs().maxCoeff(), 1e-7) << "marker " << m;
    // Zero outside the support; the compact form holds the support columns.
    std::vector<bool> in_support(model.num_dof(), false);
    for (const int d : support) in_support[d] = true;
    for (int d = 0; d < model.num_dof(); ++d) {
      if (!in_support[d]) {
        EXPECT_EQ(full.col(d), Eigen::Vector3d::Zero()) << "marker " << m << " dof " << d;
        EXPECT_LT(numeric.col(d).norm(), 1e-9) << "marker " << m << " dof " << d;
      }
    }
    auto block = compact.leftCols(support.size());
    MarkerJacobianCompact(model, data, m, block);
    for (size_t a = 0; a < support.size(); ++a) {
      EXPECT_EQ(block.col(a), full.col(support[a])) << "marker " << m << " column " << a;
    }
  }
  for (int l = 0; l < model.num_links(); ++l) {
    const std::vector<int>& support = model.LinkSupport(l);
    LinkOriginJacobian(model, data, l, full);
    const Jacobian3X numeric = NumericJacobian(
        model, q, [l](const KinematicsData& d) { return d.link_origin_in_world[l]; });
    EXPECT_LT((full - numeric).cwiseAbs().maxCoeff(), 1e-7) << "link " << l;
    auto block = compact.leftCols(support.size());
    LinkOriginJacobianCompact(model, data, l, block);
    for (size_t a = 0; a < support.size(); ++a) {
      EXPECT_EQ(block.col(a), full.col(support[a])) << "link " << l << " column " << a;
    }
  }
}

TEST(JacobianTest, MatchesCentralDifferencesOnRandomTrees) {
  std::mt19937 rng(11);
  // The reduced form under the sanitizers (60 s there in full): one tree,
  // which has every joint type and a deep chain all the same.
  const int trees = test::kSanitized ? 1 : 4, poses = test::kSanitized ? 2 : 3;
  for (int trial = 0; trial < trees; ++trial) {
    const Model model = test::RandomTreeModel(rng, 30, 2);
    // Every joint type and deep chains.
    int max_depth = 0;
    std::set<JointType> types;
    for (int l = 0; l < model.num_links(); ++l) {
      max_depth = std::max(max_depth, static_cast<int>(model.LinkSupport(l).size()));
      types.insert(model.link(l).joint.type);
    }
    EXPECT_GE(max_depth, 15);
    EXPECT_EQ(types.size(), 6u);
    for (int pose = 0; pose < poses; ++pose) {
      ExpectJacobiansMatchNumeric(model, test::RandomPose(model, rng));
    }
  }
}

TEST(JacobianTest, BallJointAtNinetyDegreesPitchKeepsRankThree) {
  Model model;
  model.AddLink(test::MakeLink("root", -1, JointType::kFree));
  model.AddLink(test::MakeLink("ball", 0, JointType::kBall, Eigen::Vector3d(0, 0.3, 0)));
  const int m0 = AddMarker(&model, "a", 1, Eigen::Vector3d(0.1, 0, 0));
  const int m1 = AddMarker(&model, "b", 1, Eigen::Vector3d(0, 0.1, 0.05));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.num_dof());
  q.segment<3>(3) = Eigen::Vector3d(0.2, -0.4, 0.1);
  // 90 degrees about y: where Euler angles lose a DOF.
  q.segment<3>(6) = Eigen::Vector3d(0, kPi / 2, 0);
  ExpectJacobiansMatchNumeric(model, q);
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  Jacobian3X j0(3, model.num_dof()), j1(3, model.num_dof());
  MarkerJacobian(model, data, m0, j0);
  MarkerJacobian(model, data, m1, j1);
  Eigen::Matrix<double, 6, 3> ball;
  ball << j0.middleCols<3>(6), j1.middleCols<3>(6);
  Eigen::JacobiSVD<Eigen::Matrix<double, 6, 3>> svd(ball);
  EXPECT_GT(svd.singularValues()[2], 0.04);
  // The local axes of a ball joint are the link's own, orthonormal at any pose.
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(data.dof_axis_in_world[6 + k].isApprox(data.world_from_link_rotation[1].col(k)));
  }
}

TEST(IntegrateTest, DifferenceInvertsIntegrate) {
  std::mt19937 rng(3);
  const Model model = test::RandomTreeModel(rng, 30, 0);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q0 = test::RandomPose(model, rng);
    Eigen::VectorXd v(model.num_dof());
    for (int i = 0; i < v.size(); ++i) v[i] = 1.5 * uniform(rng);  // |w| < pi for every ball
    const Eigen::VectorXd q1 = Integrate(model, q0, v);
    EXPECT_LT((Difference(model, q0, q1) - v).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(IntegrateTest, IntegrateInvertsDifference) {
  std::mt19937 rng(5);
  const Model model = test::RandomTreeModel(rng, 30, 2);
  KinematicsData data0(model), data1(model);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q0 = test::RandomPose(model, rng);
    Eigen::VectorXd q1 = test::RandomPose(model, rng);
    // Any pair: the rotations (and so every marker) come back exactly.
    const Eigen::VectorXd back = Integrate(model, q0, Difference(model, q0, q1));
    ForwardKinematics(model, back, &data0);
    ForwardKinematics(model, q1, &data1);
    for (int m = 0; m < model.num_markers(); ++m) {
      EXPECT_NEAR((data0.marker_in_world[m] - data1.marker_in_world[m]).norm(), 0, 1e-12);
    }
    // Rotation vectors shorter than pi / 2: the coordinates come back too.
    for (const Link& link : model.links()) {
      const int offset = link.joint.type == JointType::kFree ? 3 : 0;
      if (link.joint.type == JointType::kFree || link.joint.type == JointType::kBall) {
        q0.segment<3>(link.first_dof + offset) *= 0.6;
        q1.segment<3>(link.first_dof + offset) *= 0.6;
      }
    }
    EXPECT_LT((Integrate(model, q0, Difference(model, q0, q1)) - q1).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(IntegrateTest, OutputVariantsAllowAliasing) {
  std::mt19937 rng(9);
  const Model model = test::RandomTreeModel(rng, 12, 0);
  const Eigen::VectorXd q = test::RandomPose(model, rng);
  const Eigen::VectorXd v = 0.3 * test::RandomPose(model, rng);
  const Eigen::VectorXd expected = Integrate(model, q, v);
  Eigen::VectorXd in_place = q;
  Integrate(model, in_place, v, in_place);
  EXPECT_LT((in_place - expected).cwiseAbs().maxCoeff(), 1e-15);
  Eigen::VectorXd diff = expected;
  Difference(model, q, diff, diff);
  EXPECT_LT((diff - v).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(IntegrateTest, RotationVectorsStayContinuousThroughPi) {
  Model model;
  model.AddLink(test::MakeLink("root", -1, JointType::kFree));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(6);
  v[5] = 0.5;  // a turn on the spot about z, 0.5 rad per step
  for (int step = 1; step <= 20; ++step) {
    q = Integrate(model, q, v);
    EXPECT_NEAR(q[5], 0.5 * step, 1e-12) << "step " << step;
    EXPECT_NEAR(q.head<5>().norm(), 0, 1e-12);
  }
  // And back through identity at 4 pi.
  Eigen::VectorXd at_four_pi = Eigen::VectorXd::Zero(6);
  at_four_pi[5] = 4 * kPi - 0.1;
  v[5] = 0.2;
  EXPECT_NEAR(Integrate(model, at_four_pi, v)[5], 4 * kPi + 0.1, 1e-12);
  v[5] = 0.1;
  EXPECT_NEAR(Integrate(model, at_four_pi, v)[5], 4 * kPi, 1e-12);
}

TEST(RotationVectorNearTest, PicksTheNearestEquivalent) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d r = test::RandomUnit(rng) * (0.1 + 0.1 * trial);
    const Eigen::Matrix3d rotation = ExpSO3(r);
    const Eigen::Vector3d near = RotationVectorNear(rotation, r + 0.01 * test::RandomUnit(rng));
    EXPECT_LT((near - r).norm(), 1e-9) << "|r| = " << r.norm();
    EXPECT_TRUE(ExpSO3(near).isApprox(rotation, 1e-12));
  }
}

TEST(ExportTest, EulerRoundTripForEveryOrder) {
  std::mt19937 rng(17);
  Model model;
  model.AddLink(test::MakeLink("root", -1, JointType::kFree));
  Link ball = test::MakeLink("ball", 0, JointType::kBall, Eigen::Vector3d(0, 0.2, 0));
  ball.parent_from_joint.rotation = test::RandomRotation(rng, 1.0);
  model.AddLink(ball);
  for (EulerOrder order : {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ, EulerOrder::kYZX,
                           EulerOrder::kZXY, EulerOrder::kZYX}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = test::RandomPose(model, rng);
      for (int link = 0; link < 2; ++link) {
        const Eigen::Matrix3d local = LinkLocalRotation(model, link, q);
        const Eigen::Vector3d euler = MatrixToEuler(local, order);
        // Near a previous value 2 pi away on two channels: the same turn, unwrapped.
        const Eigen::Vector3d previous = euler + Eigen::Vector3d(2 * kPi, 0, -2 * kPi);
        const Eigen::Vector3d near =
            LinkLocalEulerNear(model, link, q, order, previous + Eigen::Vector3d::Constant(0.01));
        EXPECT_LT((near - previous).norm(), 1e-9) << ToString(order);
        EXPECT_TRUE(EulerToMatrix(near, order).isApprox(local, 1e-12));
        // BVH import: Euler channels back to the rotation vector.
        const Eigen::VectorXd before = test::RandomPose(model, rng);
        Eigen::VectorXd imported = before;
        SetLinkLocalRotation(model, link, EulerToMatrix(near, order), &imported);
        EXPECT_TRUE(LinkLocalRotation(model, link, imported).isApprox(local, 1e-12))
            << ToString(order);
        // Only that link's rotation vector changed.
        const int rotation_begin = link == 0 ? 3 : 6;
        for (int i = 0; i < model.num_dof(); ++i) {
          if (i < rotation_begin || i >= rotation_begin + 3) {
            EXPECT_EQ(imported[i], before[i]);
          }
        }
      }
    }
  }
}

TEST(ExportTest, SetLinkLocalRotationKeepsTheCurveContinuous) {
  Model model;
  model.AddLink(test::MakeLink("root", -1, JointType::kBall));
  Eigen::VectorXd q(3);
  q << 0, 0, 3.0;
  SetLinkLocalRotation(model, 0, Rot(Eigen::Vector3d::UnitZ(), 3.3), &q);
  EXPECT_NEAR((q - Eigen::Vector3d(0, 0, 3.3)).norm(), 0, 1e-12);
  q << 0, 0, 0;
  SetLinkLocalRotation(model, 0, Rot(Eigen::Vector3d::UnitZ(), 3.3), &q);
  EXPECT_NEAR((q - Eigen::Vector3d(0, 0, 3.3 - 2 * kPi)).norm(), 0, 1e-12);
}

TEST(ClampToLimitsTest, ClampsAndCounts) {
  Model model;
  model.AddLink(test::MakeLink("a", -1, JointType::kUniversal));
  model.AddLink(test::MakeLink("b", 0, JointType::kSlider, Eigen::Vector3d::Zero(),
                               Eigen::Vector3d::UnitX()));
  model.mutable_dof(0).lower = -0.5;
  model.mutable_dof(0).upper = 0.5;
  model.mutable_dof(2).lower = 0;
  Eigen::VectorXd q(3);
  q << 0.7, 10, -0.1;
  EXPECT_EQ(ClampToLimits(model, &q), 2);
  EXPECT_EQ(q, Eigen::Vector3d(0.5, 10, 0));
  EXPECT_EQ(ClampToLimits(model, &q), 0);
}

}  // namespace
}  // namespace mc
