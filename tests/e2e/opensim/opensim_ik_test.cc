// mc-solve on OpenSim's own example must give OpenSim's answer: the scaled
// gait2354 model, subject01_walk1.trc and the pipeline's IK setup, compared
// with subject01_walk1_ik.mot (OpenSim's InverseKinematics output).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "core/kinematics/kinematics.h"
#include "formats/opensim/ik_setup.h"
#include "formats/opensim/mot_file.h"
#include "formats/opensim/opensim_trial.h"
#include "formats/opensim/osim_model.h"
#include "formats/stage/pose_file.h"
#include "formats/trc/trc.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

void RunTool(const std::string& command) {
  const test::CommandResult result = test::RunCommand(command);
  ASSERT_EQ(result.exit_code, 0) << command << "\n" << result.err;
}

// One OpenSim pipeline's IK step: its files in a directory of ../shared/data.
struct Pipeline {
  const char* osim;
  const char* trc;
  const char* setup;
  const char* mot;  // OpenSim's result
};

// Runs mc-import, mc-solve and mc-export on the pipeline's trial and compares
// with OpenSim's result; the bounds are per coordinate RMS (deg, mm) and the
// per-frame RMS marker error difference (mm).
// With `moved_trc` (the trial turned and moved in the ground), only the
// coordinates below the pelvis are compared.
void CheckPipeline(const std::filesystem::path& shared_path, const Pipeline& pipeline,
                   double rotation_bound_deg, double translation_bound_mm, double marker_bound_mm,
                   const std::string& moved_trc = "") {
  const std::string osim = (shared_path / pipeline.osim).string();
  const std::string setup_path = (shared_path / pipeline.setup).string();
  const std::string trc_path =
      moved_trc.empty() ? (shared_path / pipeline.trc).string() : moved_trc;
  test::TempDir dir;
  const std::string labels = dir.File("walk.labels.h5"), pose_path = dir.File("walk.pose.h5"),
                    mot_path = dir.File("walk.mot");
  ASSERT_NO_FATAL_FAILURE(
      RunTool(test::ToolPath("mc-import") + " -q " + trc_path + " -o " + labels));
  ASSERT_NO_FATAL_FAILURE(RunTool(test::ToolPath("mc-solve") + " -q " + labels + " --model " +
                                  osim + " --ik-setup " + setup_path + " -o " + pose_path));
  ASSERT_NO_FATAL_FAILURE(
      RunTool(test::ToolPath("mc-export") + " -q " + pose_path + " -o " + mot_path));

  const Motion ours = ReadMotFile(mot_path);
  const Motion theirs = ReadMotFile((shared_path / pipeline.mot).string());
  ASSERT_EQ(ours.time_s.size(), theirs.time_s.size());  // the setup's time range
  for (size_t f = 0; f < ours.time_s.size(); ++f) {
    EXPECT_NEAR(ours.time_s[f], theirs.time_s[f], 1e-6);
  }
  ASSERT_EQ(ours.columns.size(), theirs.columns.size());
  double worst_rotation_deg = 0, worst_translation_mm = 0;
  for (size_t c = 0; c < theirs.columns.size(); ++c) {
    const std::string& name = theirs.columns[c];
    const int k = ours.ColumnIndex(name);
    ASSERT_GE(k, 0) << name;
    if (!moved_trc.empty() && name.rfind("pelvis_", 0) == 0) continue;
    const double rms = std::sqrt((ours.values.col(k) - theirs.values.col(c)).squaredNorm() /
                                 static_cast<double>(ours.time_s.size()));
    const bool translation =
        name.size() > 3 && name[name.size() - 3] == '_' && name[name.size() - 2] == 't';
    std::printf("%-18s RMS difference %.4f %s\n", name.c_str(), translation ? rms * 1e3 : rms,
                translation ? "mm" : "deg");
    if (translation) {
      worst_translation_mm = std::max(worst_translation_mm, rms * 1e3);
    } else {
      worst_rotation_deg = std::max(worst_rotation_deg, rms);
    }
  }
  EXPECT_LT(worst_rotation_deg, rotation_bound_deg);
  EXPECT_LT(worst_translation_mm, translation_bound_mm);

  if (!moved_trc.empty()) return;
  // Marker errors per frame (RMS over the markers the setup uses) of our
  // poses and of OpenSim's through the same kinematics.
  const Model model = ReadOsimModel(osim);
  const IkSetup setup = ReadIkSetupFile(setup_path);
  const TrcFile trc = ReadTrcFile(trc_path);
  const PoseData pose = ReadPoseFile(pose_path);
  ASSERT_EQ(pose.num_frames, static_cast<int>(theirs.time_s.size()));
  std::vector<char> used(model.num_markers(), 0);
  for (const IkMarkerTask& task : setup.marker_tasks) {
    const int m = model.FindMarker(task.name);
    if (m >= 0 && task.apply && task.weight > 0) used[m] = 1;
  }
  KinematicsData data(model);
  double sum_difference = 0, sum_ours = 0, sum_theirs = 0;
  for (int f = 0; f < pose.num_frames; ++f) {
    Eigen::VectorXd q;
    MotionRowToPose(theirs, f, model, &q);
    ForwardKinematics(model, q, &data);
    const MarkerPositions measured = TrcMarkers(trc, NearestTrcFrame(trc, theirs.time_s[f]), model);
    double squares = 0;
    int count = 0;
    for (int m = 0; m < model.num_markers(); ++m) {
      if (!used[m] || !measured.row(m).allFinite()) continue;
      squares += (data.marker_in_world[m] - measured.row(m).transpose()).squaredNorm();
      ++count;
    }
    const double theirs_rms = std::sqrt(squares / count);
    const double ours_rms = pose.residual_rms_m[f];
    sum_difference += (ours_rms - theirs_rms) * (ours_rms - theirs_rms);
    sum_ours += ours_rms * ours_rms;
    sum_theirs += theirs_rms * theirs_rms;
  }
  const double difference_mm = std::sqrt(sum_difference / pose.num_frames) * 1e3;
  std::printf(
      "per-frame RMS marker error: ours %.3f mm, OpenSim's %.3f mm, RMS difference "
      "%.4f mm\n",
      std::sqrt(sum_ours / pose.num_frames) * 1e3, std::sqrt(sum_theirs / pose.num_frames) * 1e3,
      difference_mm);
  EXPECT_LT(difference_mm, marker_bound_mm);
}

// The targets are 1 deg, 1 mm and 0.5 mm; measured 0.035 deg and
// 0.010 mm (lumbar_rotation, pelvis_ty) and 0.004 mm: the bounds guard
// against a regression.
TEST(OpenSimIkTest, Gait2354WalkMatchesOpenSimsResult) {
  MC_REQUIRE_SHARED_DATA("opensim-gait2354");
  CheckPipeline(shared_path,
                {"subject01_simbody.osim", "subject01_walk1.trc", "subject01_Setup_IK.xml",
                 "subject01_walk1_ik.mot"},
                0.1, 0.1, 0.05);
}

// The same trial turned by 150 degrees about the vertical and moved by
// (4, 0, -2) m: mc-solve's first frame starts from the default pose placed
// rigidly on the pelvis markers (OpenSim's slider-slider-slider-hinge-hinge-
// hinge root), so the joints below the pelvis come out the same.
TEST(OpenSimIkTest, Gait2354WalkTurnedAndMovedGivesTheSameJoints) {
  MC_REQUIRE_SHARED_DATA("opensim-gait2354");
  const TrcFile trc = ReadTrcFile((shared_path / "subject01_walk1.trc").string());
  TrcWriteData moved;
  moved.marker_names = trc.marker_names;
  moved.num_frames = trc.num_frames();
  moved.frame_rate_hz = trc.data_rate_hz;
  moved.first_frame = trc.frame_numbers[0];
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(150 * 3.14159265358979323846 / 180, Eigen::Vector3d::UnitY())
          .toRotationMatrix();
  for (size_t i = 0; i < trc.position.size(); i += 3) {
    const Eigen::Vector3d p =
        turn * Eigen::Vector3d(trc.position[i], trc.position[i + 1], trc.position[i + 2]) *
            trc.meters_per_unit +
        Eigen::Vector3d(4, 0, -2);
    moved.position_m.insert(moved.position_m.end(), {p.x(), p.y(), p.z()});
  }
  test::TempDir dir;
  const std::string moved_path = dir.File("moved.trc");
  WriteTrcFile(moved_path, moved);
  CheckPipeline(shared_path,
                {"subject01_simbody.osim", "subject01_walk1.trc", "subject01_Setup_IK.xml",
                 "subject01_walk1_ik.mot"},
                0.1, 0.1, 0.05, moved_path);
}

// opensim-models' Gait10dof18musc pipeline (a planar model: CustomJoint
// pelvis, PinJoints, spline-coupled knees, WeldJoints with rotated frames) on
// the same walk: its OutputReference/subject01.osim, IK/walk_Setup_IK.xml and
// OutputReference/IK/subject01_walk_IK.mot, with ExperimentalData/
// subject01_walk.trc (the same file as gait2354's subject01_walk1.trc), in
// ../shared/data/opensim-gait10dof18musc when the data carry them. Measured
// 0.011 deg and 0.012 mm at worst.
TEST(OpenSimIkTest, Gait10dofWalkMatchesOpenSimsResult) {
  // Not yet part of ../shared/data (its origin is in tests/data/MANIFEST.md):
  // skipped without it even where the shared data are required.
  const std::filesystem::path shared_path = test::SharedDataDir() / "opensim-gait10dof18musc";
  if (test::SharedDataDir().empty() || !std::filesystem::exists(shared_path)) {
    GTEST_SKIP() << "../shared/data/opensim-gait10dof18musc is absent (optional data, see "
                    "tests/data/MANIFEST.md)";
  }
  CheckPipeline(
      shared_path,
      {"subject01.osim", "subject01_walk.trc", "walk_Setup_IK.xml", "subject01_walk_IK.mot"}, 0.1,
      0.1, 0.05);
}

}  // namespace
}  // namespace mc
