// The costs of mc-solve --smooth (smooth_costs.h): the marker residual's
// analytic Jacobian blocks (compact marker Jacobian times Jr) against central
// differences, at increments away from zero and on a model with free, ball
// (limited and unlimited), universal and hinge joints; the acceleration term
// is zero for a constant angular velocity and equals the second difference
// otherwise.

#include "tools/mc-solve/smooth_costs.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "formats/subject/model_file.h"
#include "tests/support/test_support.h"

namespace mc::smooth_internal {
namespace {

TEST(SmoothCostsTest, MarkerJacobianMatchesCentralDifferences) {
  Model model = ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string());
  ReadMarkerSetFile((test::SourceDir() / "models" / "human41.markers40.yaml").string(), &model);
  const std::vector<JointBlock> blocks = MakeJointBlocks(model);
  const std::vector<std::vector<int>> support = LinkSupportBlocks(model, blocks);
  bool local = false, additive = false;
  for (const JointBlock& b : blocks) {
    if (b.rotation_offset >= 0) (b.rotation_local ? local : additive) = true;
  }
  ASSERT_TRUE(local && additive) << "the model should have both kinds of rotation blocks";

  WindowData data(model, blocks, 1);
  data.num_frames = 1;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const Eigen::VectorXd q0 = model.DefaultPose();
  for (int i = 0; i < model.num_dof(); ++i) {
    data.q0[i] = q0[i] + 0.3 * uniform(rng);
    data.Delta(0)[i] = 0.2 * uniform(rng);  // away from 0: Jr(d) is not the identity
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    for (int k = 0; k < 3; ++k) data.targets[0](m, k) = uniform(rng);
  }
  data.Evaluate();

  const double h = 1e-6;
  double worst = 0;
  for (int m = 0; m < model.num_markers(); ++m) {
    const std::vector<int>& marker_blocks = support[model.marker(m).link];
    MarkerCost cost(&data, 0, m, marker_blocks);
    std::vector<std::vector<double>> jacobian(marker_blocks.size());
    std::vector<double*> jacobian_ptrs;
    std::vector<const double*> parameters;
    for (size_t s = 0; s < marker_blocks.size(); ++s) {
      jacobian[s].resize(3 * blocks[marker_blocks[s]].size);
      jacobian_ptrs.push_back(jacobian[s].data());
      parameters.push_back(data.Delta(0) + blocks[marker_blocks[s]].first_dof);
    }
    double residual[3];
    ASSERT_TRUE(cost.Evaluate(parameters.data(), residual, jacobian_ptrs.data()));
    for (size_t s = 0; s < marker_blocks.size(); ++s) {
      const JointBlock& block = blocks[marker_blocks[s]];
      for (int c = 0; c < block.size; ++c) {
        double& x = data.Delta(0)[block.first_dof + c];
        const double saved = x;
        double plus[3], minus[3];
        x = saved + h;
        data.Evaluate();
        cost.Evaluate(parameters.data(), plus, nullptr);
        x = saved - h;
        data.Evaluate();
        cost.Evaluate(parameters.data(), minus, nullptr);
        x = saved;
        for (int r = 0; r < 3; ++r) {
          const double numeric = (plus[r] - minus[r]) / (2 * h);
          const double analytic = jacobian[s][r * block.size + c];
          EXPECT_NEAR(analytic, numeric, 1e-6)
              << model.marker(m).name << " d/d " << model.dof(block.first_dof + c).name;
          worst = std::max(worst, std::abs(analytic - numeric));
        }
      }
    }
    data.Evaluate();
  }
  RecordProperty("worst_jacobian_error", std::to_string(worst));
}

// One ball joint, local increments: frames turning by w per step give no
// acceleration; steps w then 2w (same axis, h apart) give w / h^2 times the
// scale.
TEST(SmoothCostsTest, AccelerationOfABallJoint) {
  Model model;
  Link root;
  root.name = "root";
  root.joint.type = JointType::kBall;
  model.AddLink(root);
  const std::vector<JointBlock> blocks = MakeJointBlocks(model);
  ASSERT_EQ(blocks.size(), 1u);
  ASSERT_TRUE(blocks[0].rotation_local);
  WindowData data(model, blocks, 3);
  data.num_frames = 3;
  const Eigen::Vector3d r0(0.4, -0.2, 0.9), w(0.03, 0.05, -0.02);
  const double h = 1.0 / 30.0;
  const std::vector<double> scale(3, 0.5);
  auto set_frames = [&](double second_step) {
    const Eigen::Matrix3d r_0 = ExpSO3(r0);
    const Eigen::Matrix3d frames[3] = {r_0, r_0 * ExpSO3(w),
                                       r_0 * ExpSO3(w) * ExpSO3(second_step * w)};
    for (int f = 0; f < 3; ++f) {
      const Eigen::Vector3d r = RotationVectorNear(frames[f], r0);
      for (int k = 0; k < 3; ++k) {
        data.q0[f * 3 + k] = r[k];
        data.Delta(f)[k] = 0;
      }
    }
  };
  for (double second_step : {1.0, 2.0}) {
    set_frames(second_step);
    std::unique_ptr<ceres::CostFunction> cost(
        MakeAccelerationCost<3>(data, blocks[0], scale.data(), 1, h, h));
    const double* parameters[3] = {data.Delta(0), data.Delta(1), data.Delta(2)};
    double residual[3];
    ASSERT_TRUE(cost->Evaluate(parameters, residual, nullptr));
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(residual[k], 0.5 * (second_step - 1.0) * w[k] / (h * h), 1e-9)
          << "second step " << second_step;
    }
  }
}

}  // namespace
}  // namespace mc::smooth_internal
