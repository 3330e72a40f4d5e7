// The rigid subjects of calibration trials: a floor frame's markers lie at
// their world positions when its free joint is at rest.

#include "tools/mc-synth/rigid_body_model.h"

#include <gtest/gtest.h>

#include "core/kinematics/kinematics.h"
#include "formats/calibration/floor_file.h"
#include "formats/calibration/wand_file.h"
#include "tests/support/test_support.h"
#include "tools/mc-synth/static_markers.h"
#include "tools/mc-synth/wand_wave.h"

namespace mc {
namespace {

TEST(RigidBodyModel, OneFreeLinkWithTheMarkersWhereTheyAreGiven) {
  const Model model = RigidBodyModel("thing", {"A", "B"}, {{0.1, 0, 0}, {0, 0.2, 0.3}});
  ASSERT_EQ(model.num_links(), 1);
  EXPECT_EQ(model.link(0).joint.type, JointType::kFree);
  EXPECT_EQ(model.name, "thing");
  ASSERT_EQ(model.num_markers(), 2);
  EXPECT_EQ(model.marker(1).name, "B");
  EXPECT_EQ(model.marker(1).marker_in_link, Eigen::Vector3d(0, 0.2, 0.3));
}

TEST(RigidBodyModel, AFloorFrameRestsAtItsWorldPositions) {
  const FloorFrame floor =
      ReadFloorFile((test::SourceDir() / "tools/mc-calibrate/lframe.yaml").string());
  const Model model = StaticMarkersModel(floor);
  ASSERT_EQ(model.num_markers(), static_cast<int>(floor.markers.size()));
  KinematicsData data(model);
  ForwardKinematics(model, Eigen::VectorXd::Zero(model.num_dof()), &data);
  for (size_t i = 0; i < floor.markers.size(); ++i) {
    EXPECT_EQ(model.marker(static_cast<int>(i)).name, floor.markers[i].name);
    EXPECT_LT((data.marker_in_world[i] - floor.markers[i].position_in_world).norm(), 1e-15);
  }
}

TEST(RigidBodyModel, AWandsMarkersLieAlongItsXAxis) {
  const Wand wand = ReadWandFile((test::SourceDir() / "tools/mc-calibrate/wand500.yaml").string());
  const Model model = WandModel(wand);
  EXPECT_EQ(model.name, "wand");
  ASSERT_EQ(model.num_markers(), wand.marker_count);
  for (int i = 0; i < wand.marker_count; ++i) {
    EXPECT_EQ(model.marker(i).name, wand.marker_names[i]);
    EXPECT_EQ(model.marker(i).marker_in_link, Eigen::Vector3d(wand.marker_position_m[i], 0, 0));
  }
}

}  // namespace
}  // namespace mc
