// The per-frame paths allocate nothing once their workspaces exist: counts
// every malloc of the process (Eigen's and operator new's) while they run.

#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <random>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "tests/core/kinematics/test_models.h"
#include "tests/support/allocation_counter.h"

namespace mc {
namespace {

class AllocationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::kCanCountAllocations) {
      GTEST_SKIP() << "malloc cannot be counted in this build (sanitizer or not glibc)";
    }
  }
};

TEST_F(AllocationTest, CounterSeesEigenAndNew) {
  test::AllocationCounter counter;
  Eigen::VectorXd v(100);
  auto* p = new std::vector<int>(10);
  delete p;
  EXPECT_GE(counter.Stop(), 2);
  v.setZero();
}

TEST_F(AllocationTest, KinematicsHotPathsAllocateNothing) {
  std::mt19937 rng(61);
  const Model model = test::RandomTreeModel(rng, 30, 2);
  KinematicsData data(model);
  const Eigen::VectorXd q = test::RandomPose(model, rng);
  const Eigen::VectorXd v = 0.1 * test::RandomPose(model, rng);
  Eigen::VectorXd out(model.num_dof());
  Jacobian3X full(3, model.num_dof()), compact(3, model.num_dof());
  test::AllocationCounter counter;
  ForwardKinematics(model, q, &data);
  Integrate(model, q, v, out);
  Difference(model, q, out, out);
  for (int m = 0; m < model.num_markers(); ++m) {
    MarkerJacobian(model, data, m, full);
    MarkerJacobianCompact(model, data, m,
                          compact.leftCols(model.LinkSupport(model.marker(m).link).size()));
  }
  for (int l = 0; l < model.num_links(); ++l) {
    LinkOriginJacobian(model, data, l, full);
  }
  EXPECT_EQ(counter.Stop(), 0);
}

// Five warm-started solves of a moving pose (one marker missing per frame
// when drop_markers): after the first, none allocates.
void ExpectWarmStartedIkAllocatesNothing(const Model& model, const MarkerIkOptions& options,
                                         bool drop_markers, std::mt19937& rng) {
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  Eigen::VectorXd truth = 0.5 * test::RandomPose(model, rng);
  KinematicsData data(model);
  MarkerPositions targets(model.num_markers(), 3);
  Eigen::VectorXd q = truth;
  for (int frame = 0; frame < 5; ++frame) {
    truth = Integrate(model, truth, 0.05 * test::RandomPose(model, rng));
    ForwardKinematics(model, truth, &data);
    for (int m = 0; m < model.num_markers(); ++m) {
      targets.row(m) = data.marker_in_world[m].transpose();
    }
    if (drop_markers) targets.row(frame).setConstant(std::numeric_limits<double>::quiet_NaN());
    // The first solve may size the summary's message; later ones reuse it.
    test::AllocationCounter counter;
    SolveMarkerIk(model, options, targets, &q, &workspace, &summary);
    const long count = counter.Stop();
    EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
    if (frame > 0) {
      EXPECT_EQ(count, 0) << "frame " << frame;
    }
  }
}

TEST_F(AllocationTest, WarmStartedMarkerIkAllocatesNothing) {
  std::mt19937 rng(67);
  Model model = test::HumanLikeModel(rng, 3);
  model.mutable_dof(model.link(model.FindLink("knee_l")).first_dof).upper = 0.2;
  ExpectWarmStartedIkAllocatesNothing(model, MarkerIkOptions(), true, rng);
}

// The same with spline-coupled knees (an OpenSim knee) and per-DOF prior
// weights (coordinate tasks).
TEST_F(AllocationTest, CoupledMarkerIkAllocatesNothing) {
  std::mt19937 rng(71);
  Model model = test::HumanLikeModel(rng, 3);
  for (const char* knee : {"knee_l", "knee_r"}) {
    CoupledAxis coupled;
    coupled.axis = Eigen::Vector3d::UnitY();
    coupled.function =
        CoordinateFunction::Spline({-2, -1, 0, 1, 2}, {-0.42, -0.41, -0.40, -0.40, -0.41});
    model.mutable_link(model.FindLink(knee)).joint.coupled_before = {coupled};
  }
  MarkerIkOptions options;
  options.dof_prior_weight.assign(model.num_dof(), 1e-4);
  ExpectWarmStartedIkAllocatesNothing(model, options, false, rng);
}

}  // namespace
}  // namespace mc
