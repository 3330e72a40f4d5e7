// The per-frame paths allocate nothing once their workspaces exist: counts
// every malloc of the process (Eigen's and operator new's) while they run.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <limits>
#include <random>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "tests/core/kinematics/test_models.h"

#if defined(__SANITIZE_ADDRESS__)
#define MC_COUNT_MALLOC 0  // the sanitizer owns malloc
#elif defined(__GLIBC__)
#define MC_COUNT_MALLOC 1
#else
#define MC_COUNT_MALLOC 0
#endif

#if MC_COUNT_MALLOC
namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

// glibc's own entry points: this executable's malloc interposes the C
// library's for the whole process, operator new and Eigen included.
extern "C" void* __libc_malloc(size_t size);
extern "C" void* __libc_realloc(void* pointer, size_t size);
extern "C" void* malloc(size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  return __libc_malloc(size);
}
extern "C" void* realloc(void* pointer, size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  return __libc_realloc(pointer, size);
}
#endif

namespace mc {
namespace {

class AllocationCounter {
 public:
  AllocationCounter() {
#if MC_COUNT_MALLOC
    allocations = 0;
    counting = true;
#endif
  }
  long Stop() {
#if MC_COUNT_MALLOC
    counting = false;
    return allocations;
#else
    return 0;
#endif
  }
};

class AllocationTest : public ::testing::Test {
 protected:
  void SetUp() override {
#if !MC_COUNT_MALLOC
    GTEST_SKIP() << "malloc cannot be counted in this build (sanitizer or not glibc)";
#endif
  }
};

TEST_F(AllocationTest, CounterSeesEigenAndNew) {
  AllocationCounter counter;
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
  AllocationCounter counter;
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

TEST_F(AllocationTest, WarmStartedMarkerIkAllocatesNothing) {
  std::mt19937 rng(67);
  Model model = test::HumanLikeModel(rng, 3);
  model.mutable_dof(model.link(model.FindLink("knee_l")).first_dof).upper = 0.2;
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  MarkerIkOptions options;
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
    targets.row(frame).setConstant(std::numeric_limits<double>::quiet_NaN());
    // The first solve may size the summary's message; later ones reuse it.
    AllocationCounter counter;
    SolveMarkerIk(model, options, targets, &q, &workspace, &summary);
    const long count = counter.Stop();
    EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
    if (frame > 0) {
      EXPECT_EQ(count, 0) << "frame " << frame;
    }
  }
}

}  // namespace
}  // namespace mc
