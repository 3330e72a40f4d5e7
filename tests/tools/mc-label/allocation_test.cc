// The tracking loop allocates nothing per frame once its buffers exist:
// counts every malloc of the process while Tracker::Step runs (with occluded
// markers, ghosts and a re-acquisition, so that every stage runs).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <random>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "formats/subject/model_file.h"
#include "pipeline/labeling/tracker.h"
#include "tests/support/allocation_counter.h"
#include "tests/support/test_support.h"
#include "tools/mc-synth/motion.h"

namespace mc {
namespace {

TEST(LabelAllocation, TrackerStepAllocatesNothing) {
  if (!test::kCanCountAllocations) {
    GTEST_SKIP() << "malloc cannot be counted in this build (sanitizer or not glibc)";
  }
  Model model = ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string());
  ProceduralMotionOptions motion;
  motion.duration_s = 5;
  const Eigen::MatrixXd q = ProceduralMotion(model, motion);
  const int M = model.num_markers();
  KinematicsData fk(model);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.0003);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::vector<std::vector<Eigen::Vector3d> > frames;
  for (int t = 0; t < q.rows(); ++t) {
    ForwardKinematics(model, q.row(t).transpose(), &fk);
    std::vector<Eigen::Vector3d> points;
    for (int m = 0; m < M; ++m) {
      // Markers 0-6 vanish for frames 60-90; others drop out at random.
      if ((m < 7 && t >= 60 && t < 90) || uniform(rng) < 0.03) continue;
      points.push_back(fk.marker_in_world[m] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    points.push_back(
        Eigen::Vector3d(3 * uniform(rng) - 1.5, 3 * uniform(rng) - 1.5, 2 * uniform(rng)));
    std::shuffle(points.begin(), points.end(), rng);
    frames.push_back(points);
  }
  Tracker tracker(model, TrackerOptions(), M + 1);
  std::vector<int32_t> labels(M);
  std::vector<uint8_t> flags(M);
  std::vector<float> confidence(M);
  std::vector<double> pose(model.num_dof());
  const FrameLabelsView view{labels.data(), flags.data(), confidence.data(), pose.data()};
  tracker.Start(Eigen::VectorXd(q.row(0).transpose()));
  constexpr int kWarmup = 40;
  for (int t = 0; t < kWarmup; ++t) tracker.Step(frames[t].data(), frames[t].size(), view);
  test::AllocationCounter counter;
  int64_t labeled = 0, reacquired = 0;
  for (size_t t = kWarmup; t < frames.size(); ++t) {
    const TrackStep step = tracker.Step(frames[t].data(), static_cast<int>(frames[t].size()), view);
    labeled += step.num_labeled;
    reacquired += step.num_reacquired;
  }
  EXPECT_EQ(counter.Stop(), 0);
  EXPECT_GT(labeled, 0.9 * M * (frames.size() - kWarmup));
  EXPECT_GT(reacquired, 0);
}

}  // namespace
}  // namespace mc
