#include "tools/mc-synth/motion.h"

#include <gtest/gtest.h>

#include "core/kinematics/kinematics.h"
#include "formats/subject/model_file.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

Model LoadModel(const std::string& name) {
  return ReadModelFile((test::SourceDir() / "models" / (name + ".yaml")).string());
}

class ProceduralMotionTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ProceduralMotionTest, StaysInLimitsInTheVolumeAndMovesSmoothly) {
  const Model model = LoadModel(GetParam());
  ProceduralMotionOptions options;
  options.duration_s = 8;
  options.frame_rate_hz = 30;
  const Eigen::MatrixXd motion = ProceduralMotion(model, options);
  ASSERT_EQ(motion.rows(), 240);
  ASSERT_EQ(motion.cols(), model.num_dof());
  const Eigen::VectorXd lower = model.LowerLimits(), upper = model.UpperLimits();
  KinematicsData data(model);
  for (int f = 0; f < motion.rows(); ++f) {
    const Eigen::VectorXd q = motion.row(f).transpose();
    for (int d = 6; d < model.num_dof(); ++d) {
      ASSERT_GE(q[d], lower[d] - 1e-12) << model.dof(d).name << " frame " << f;
      ASSERT_LE(q[d], upper[d] + 1e-12) << model.dof(d).name << " frame " << f;
    }
    ForwardKinematics(model, q, &data);
    for (int m = 0; m < model.num_markers(); ++m) {
      const Eigen::Vector3d& x = data.marker_in_world[m];
      ASSERT_LT(x.head<2>().norm(), 1.5) << model.marker(m).name << " frame " << f;
      ASSERT_GT(x.z(), -0.05) << model.marker(m).name << " below the floor in frame " << f;
      ASSERT_LT(x.z(), 2.2);
    }
    if (f > 0) {
      // No joint moves faster than ~6 rad/s (0.2 rad per frame at 30 Hz).
      const Eigen::VectorXd v = Difference(model, motion.row(f - 1).transpose(), q);
      ASSERT_LT(v.tail(model.num_dof() - 3).cwiseAbs().maxCoeff(), 0.2) << "frame " << f;
    }
  }
  // Every DOF moves (so every DOF is exercised by the later stages).
  for (int d = 0; d < model.num_dof(); ++d) {
    const double range = motion.col(d).maxCoeff() - motion.col(d).minCoeff();
    EXPECT_GT(range, 1e-3) << model.dof(d).name << " never moves";
  }
}

INSTANTIATE_TEST_SUITE_P(Models, ProceduralMotionTest,
                         ::testing::Values("human20", "human34", "human41", "human115"));

TEST(ProceduralMotion, IsReproducibleWithASeed) {
  const Model model = LoadModel("human41");
  ProceduralMotionOptions options;
  options.duration_s = 2;
  const Eigen::MatrixXd a = ProceduralMotion(model, options);
  const Eigen::MatrixXd b = ProceduralMotion(model, options);
  options.seed = 2;
  const Eigen::MatrixXd c = ProceduralMotion(model, options);
  EXPECT_EQ(a, b);
  EXPECT_GT((a - c).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(ResampleMotion, KeepsTheSamplesItHitsAndInterpolatesBetween) {
  const Model model = LoadModel("human41");
  ProceduralMotionOptions options;
  options.duration_s = 2;
  options.frame_rate_hz = 120;
  const Eigen::MatrixXd fast = ProceduralMotion(model, options);
  const Eigen::MatrixXd slow = ResampleMotion(model, fast, 120, 30);
  ASSERT_EQ(slow.rows(), (fast.rows() - 1) / 4 + 1);
  for (int f = 0; f < slow.rows(); ++f) {
    EXPECT_LT((slow.row(f) - fast.row(4 * f)).cwiseAbs().maxCoeff(), 1e-9) << f;
  }
  const Eigen::MatrixXd up = ResampleMotion(model, slow, 30, 60);
  EXPECT_LT((up.row(1) - 0.5 * (slow.row(0) + slow.row(1))).cwiseAbs().maxCoeff(), 0.01);
}

}  // namespace
}  // namespace mc
