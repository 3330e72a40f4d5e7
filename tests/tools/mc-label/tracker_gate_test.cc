// The tracker's gates after a gap: a marker unseen while three labeled
// markers of its link place the link is predicted as well as they are, so
// its gate does not widen with the gap, and it does not take a close
// neighbour's point that lies off that neighbour's prediction
// (nick_freeform's right toe markers, 26 mm apart:
// tests/e2e/label_real/README.md).

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "formats/subject/model_file.h"
#include "pipeline/labeling/tracker.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

TEST(LabelTrackerGate, AMarkerHiddenOnATrackedLinkDoesNotTakeItsNeighboursPoint) {
  const Model model = ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string());
  const Eigen::VectorXd pose = model.DefaultPose();
  KinematicsData fk(model);
  ForwardKinematics(model, pose, &fk);
  // The head's four markers: RBHD hidden, LBHD's point moved towards it.
  const int near = model.FindMarker("LBHD"), hidden = model.FindMarker("RBHD");
  ASSERT_GE(near, 0);
  ASSERT_GE(hidden, 0);
  for (const char* name : {"LFHD", "RFHD", "LBHD"}) {
    ASSERT_EQ(model.marker(model.FindMarker(name)).link, model.marker(hidden).link) << name;
  }
  // A subject whose fit leaves residuals of a poor calibration (nick's
  // 16 mm): labels stay unless far off.
  TrackerOptions options;
  options.outlier_min_m = 0.05;
  const int M = model.num_markers();
  Tracker tracker(model, options, M);
  tracker.Start(pose);
  std::vector<int32_t> point(M);
  std::vector<uint8_t> flags(M);
  std::vector<float> confidence(M);
  std::vector<double> q(model.num_dof());
  const FrameLabelsView view{point.data(), flags.data(), confidence.data(), q.data()};
  // Every marker's point but RBHD's (point k is marker_of[k]'s).
  std::vector<Eigen::Vector3d> points;
  std::vector<int> marker_of;
  for (int m = 0; m < M; ++m) {
    if (m == hidden) continue;
    points.push_back(fk.marker_in_world[m]);
    marker_of.push_back(m);
  }
  const int near_point =
      static_cast<int>(std::find(marker_of.begin(), marker_of.end(), near) - marker_of.begin());
  // RBHD hidden for 12 frames while the other three place the head; its
  // gate would have widened to the 15 cm maximum.
  for (int frame = 0; frame < 12; ++frame) {
    tracker.Step(points.data(), static_cast<int>(points.size()), view);
    ASSERT_EQ(point[near], near_point) << "frame " << frame;
    ASSERT_LT(point[hidden], 0);
  }
  // LBHD's point 35 mm off its prediction towards RBHD (110 mm away): within
  // LBHD's 5 cm gate, and 75 mm from RBHD's prediction, which a gate of
  // 15 cm made the cheaper label.
  const Eigen::Vector3d towards = fk.marker_in_world[hidden] - fk.marker_in_world[near];
  ASSERT_GT(towards.norm(), 0.1);
  points[near_point] += 0.035 * towards.normalized();
  tracker.Step(points.data(), static_cast<int>(points.size()), view);
  EXPECT_EQ(point[near], near_point);
  EXPECT_LT(point[hidden], 0);
}

}  // namespace
}  // namespace mc
