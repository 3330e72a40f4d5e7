// OpenSim's gait2354 example (../shared/data/opensim-gait2354): the scaled
// model read from its .osim, driven by OpenSim's own IK result, must put the
// markers where the trial measured them (as well as OpenSim's IK fitted them:
// tests/e2e/opensim_ik_test.cc compares our IK with OpenSim's).

#include <gtest/gtest.h>

#include <cmath>

#include "core/kinematics/kinematics.h"
#include "formats/opensim/mot_file.h"
#include "formats/opensim/opensim_trial.h"
#include "formats/opensim/osim_model.h"
#include "formats/subject/model_file.h"
#include "formats/trc/trc.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

TEST(Gait2354Test, ReadsTheScaledModel) {
  MC_REQUIRE_SHARED_DATA("opensim-gait2354");
  const Model model = ReadOsimModel((shared_path / "subject01_simbody.osim").string());
  EXPECT_EQ(model.name, "subject01");
  EXPECT_EQ(model.num_dof(), 23);
  EXPECT_EQ(model.num_markers(), 39);
  const Motion mot = ReadMotFile((shared_path / "subject01_walk1_ik.mot").string());
  for (const std::string& column : mot.columns) {
    bool found = false;
    for (const Dof& dof : model.dofs()) found |= dof.name == column;
    EXPECT_TRUE(found) << column;
  }
  // The knee's translations follow its angle through scaled splines.
  const Link& tibia = model.link(model.FindLink("tibia_r"));
  EXPECT_EQ(tibia.joint.type, JointType::kHinge);
  EXPECT_EQ(tibia.joint.coupled_before.size(), 2u);
  EXPECT_EQ(model.dof(tibia.first_dof).name, "knee_angle_r");
  // The YAML model file stores all of it.
  const Model again = ParseModelYaml(ModelToYaml(model), "again.yaml");
  ASSERT_EQ(again.num_dof(), model.num_dof());
  Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(model.num_dof(), -0.5, 0.4);
  KinematicsData a(model), b(again);
  ForwardKinematics(model, q, &a);
  ForwardKinematics(again, q, &b);
  for (int m = 0; m < model.num_markers(); ++m) {
    EXPECT_LT((a.marker_in_world[m] - b.marker_in_world[m]).norm(), 1e-12);
  }
  for (int d = 0; d < model.num_dof(); ++d) EXPECT_EQ(again.dof(d).name, model.dof(d).name);
}

// The generic (unscaled) model of the same pipeline reads too, with the
// same tree and coordinates.
TEST(Gait2354Test, ReadsTheGenericModel) {
  MC_REQUIRE_SHARED_DATA("opensim-gait2354");
  const Model generic = ReadOsimModel((shared_path / "gait2354_simbody.osim").string());
  const Model scaled = ReadOsimModel((shared_path / "subject01_simbody.osim").string());
  ASSERT_EQ(generic.num_dof(), scaled.num_dof());
  ASSERT_EQ(generic.num_links(), scaled.num_links());
  for (int d = 0; d < generic.num_dof(); ++d) {
    EXPECT_EQ(generic.dof(d).name, scaled.dof(d).name);
  }
  // Scaling stretched the knee's spline (MultiplierFunction scale 1.14724).
  const Link& generic_knee = generic.link(generic.FindLink("tibia_r"));
  const Link& scaled_knee = scaled.link(scaled.FindLink("tibia_r"));
  EXPECT_NEAR(scaled_knee.joint.coupled_before[1].function.Value(-1) /
                  generic_knee.joint.coupled_before[1].function.Value(-1),
              1.14724, 1e-9);
}

// OpenSim's IK poses through our forward kinematics against the measured
// markers: if a joint convention were wrong the errors would be centimetres.
TEST(Gait2354Test, OpenSimPosesPutTheMarkersOnTheTrial) {
  MC_REQUIRE_SHARED_DATA("opensim-gait2354");
  const Model model = ReadOsimModel((shared_path / "subject01_simbody.osim").string());
  const Motion mot = ReadMotFile((shared_path / "subject01_walk1_ik.mot").string());
  const TrcFile trc = ReadTrcFile((shared_path / "subject01_walk1.trc").string());
  KinematicsData data(model);
  double sum = 0;
  int count = 0;
  double worst = 0;
  for (size_t f = 0; f < mot.time_s.size(); ++f) {
    Eigen::VectorXd q;
    ASSERT_EQ(MotionRowToPose(mot, static_cast<int>(f), model, &q), 23);
    ForwardKinematics(model, q, &data);
    const MarkerPositions measured = TrcMarkers(trc, NearestTrcFrame(trc, mot.time_s[f]), model);
    for (int m = 0; m < model.num_markers(); ++m) {
      if (!measured.row(m).allFinite()) continue;
      const double e = (data.marker_in_world[m] - measured.row(m).transpose()).norm();
      sum += e * e;
      ++count;
      worst = std::max(worst, e);
    }
  }
  const double rms = std::sqrt(sum / count);
  std::printf("OpenSim's poses: marker RMS %.2f mm, max %.2f mm over %d\n", rms * 1e3, worst * 1e3,
              count);
  // 22.0 mm RMS, 85 mm at worst (the acromia, weight 0.5): OpenSim's own fit
  // of this trial; a wrong joint convention adds centimetres.
  EXPECT_LT(rms, 0.023);
  EXPECT_LT(worst, 0.09);
}

}  // namespace
}  // namespace mc
