// A real BVH client: mc-export (RunExport) writes synthetic trials of the
// virtual studio as BVH, headless Blender (Debian's 3.4) imports them, and
// every bone head's world position in every frame matches the project's
// forward kinematics of the pose file's model at its q within 0.1 mm,
// for every rotation order, both up axes, three length units and the 20-,
// 41- and 115-DOF models (one Blender run imports all the files).
//
// Skipped, with a message, when `blender` is not on PATH
// (scripts/install-deps installs it).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>

#include "core/geometry/rotation.h"
#include "formats/stage/pose_file.h"
#include "formats/subject/bvh.h"
#include "formats/subject/model_file.h"
#include "tests/support/bvh_clips.h"
#include "tests/tools/mc-export/export_test_util.h"
#include "tools/mc-export/bvh_writer.h"
#include "tools/mc-export/export.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

struct Case {
  Case(std::string trial, EulerOrder order, std::string up, std::string units)
      : trial(std::move(trial)), order(order), up(std::move(up)), units(std::move(units)) {}
  std::string trial;  // <trial>.pose.h5
  EulerOrder order;
  std::string up;
  std::string units;
  Model model;  // the pose file's
  Eigen::MatrixXd q;
  std::string csv_path;
};

bool BlenderOnPath() { return test::RunCommand("command -v blender").exit_code == 0; }

// (frame, bone) -> position from the script's CSV.
std::map<std::pair<int, std::string>, Eigen::Vector3d> ReadPositions(const std::string& path) {
  std::map<std::pair<int, std::string>, Eigen::Vector3d> positions;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::string frame, bone, x, y, z;
    std::getline(fields, frame, ',');
    std::getline(fields, bone, ',');
    std::getline(fields, x, ',');
    std::getline(fields, y, ',');
    std::getline(fields, z, ',');
    positions[{std::stoi(frame), bone}] = Eigen::Vector3d(std::stod(x), std::stod(y), std::stod(z));
  }
  return positions;
}

TEST(BlenderTest, ImportedBoneHeadsMatchForwardKinematics) {
  if (!BlenderOnPath()) {
    GTEST_SKIP() << "blender is not on PATH: this test imports the exported BVH in a real "
                    "client (install it with scripts/install-deps or apt-get install blender)";
  }
  test::TempDir dir;
  // Synthetic trials (the virtual studio's pose files, 1 s at 30 Hz), and one
  // with a parent_from_joint rotation on every link (folded into the
  // channels), made from the human41 trial with another model in /model.
  for (const char* name : {"human20", "human41", "human115"}) {
    SynthOptions synth;
    synth.model = name;
    synth.duration_s = 1.0;
    synth.pose_path = dir.File(std::string(name) + ".pose.h5");
    RunSynth(synth);
  }
  {
    PoseData pose = ReadPoseFile(dir.File("human41.pose.h5"));
    pose.trial.model_yaml =
        ModelToYaml(test::WithRandomOrientations(test::RepoModel("human41"), 11));
    Provenance provenance;
    provenance.creator = "export_blender_test";
    WritePoseFile(dir.File("oriented.pose.h5"), pose, provenance);
  }

  std::vector<Case> cases;
  const EulerOrder orders[] = {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ,
                               EulerOrder::kYZX, EulerOrder::kZXY, EulerOrder::kZYX};
  for (EulerOrder order : orders) {
    for (const char* up : {"z", "y"}) cases.emplace_back("human41", order, up, "cm");
  }
  cases.emplace_back("human115", EulerOrder::kZXY, "z", "cm");
  cases.emplace_back("human115", EulerOrder::kYXZ, "y", "mm");
  cases.emplace_back("human20", EulerOrder::kZYX, "z", "m");
  cases.emplace_back("oriented", EulerOrder::kZXY, "z", "cm");

  std::string args;
  for (size_t i = 0; i < cases.size(); ++i) {
    Case& c = cases[i];
    const std::string pose_path = dir.File(c.trial + ".pose.h5");
    const PoseData pose = ReadPoseFile(pose_path);
    c.model = ParseModelYaml(pose.trial.model_yaml, pose_path);
    c.q = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        pose.q.data(), pose.num_frames, pose.num_coordinates());
    ExportOptions options;
    options.input_path = pose_path;
    options.output_path = dir.File("case" + std::to_string(i) + ".bvh");
    options.rotation_order = ToString(c.order);
    options.up = c.up;
    options.units = c.units;
    RunExport(options);
    c.csv_path = dir.File("case" + std::to_string(i) + ".csv");
    const double meters_per_unit = c.units == "m" ? 1.0 : c.units == "cm" ? 0.01 : 0.001;
    char scale[32];
    std::snprintf(scale, sizeof(scale), "%.17g", meters_per_unit);
    args += " " + options.output_path + " " + c.csv_path + " " + scale;
  }
  const std::string script =
      (test::SourceDir() / "tests/tools/mc-export/blender_bvh_positions.py").string();
  const auto start = std::chrono::steady_clock::now();
  const test::CommandResult r = test::RunCommand(
      "blender -b --factory-startup --python-exit-code 3 --python " + script + " --" + args);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  RecordProperty("blender_seconds", std::to_string(seconds));

  // Blender's importer (axis_forward -Z, axis_up Y) turns BVH into its Z-up
  // world by Rx(+90 deg); the BVH is bvh_from_world * world.
  const Eigen::Matrix3d blender_from_bvh =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).matrix();
  for (const Case& c : cases) {
    const auto positions = ReadPositions(c.csv_path);
    const std::vector<std::string> names = BvhJointNames(c.model);
    const auto origins = test::LinkOrigins(c.model, c.q);
    const Eigen::Matrix3d blender_from_world = blender_from_bvh * BvhFromWorld(c.up);
    double worst = 0;
    int compared = 0;
    for (Eigen::Index t = 0; t < c.q.rows(); ++t) {
      for (int l = 0; l < c.model.num_links(); ++l) {
        const auto found = positions.find({static_cast<int>(t) + 1, names[l]});
        ASSERT_NE(found, positions.end())
            << c.csv_path << " has no bone " << names[l] << " in frame " << t + 1;
        worst = std::max(worst, (found->second - blender_from_world * origins[t][l]).norm());
        ++compared;
      }
    }
    EXPECT_EQ(compared, c.q.rows() * c.model.num_links());
    EXPECT_LT(worst, 1e-4) << c.trial << " " << ToString(c.order) << " up " << c.up << " "
                           << c.units;
    std::printf("blender: %-8s %s up %s %-2s %3d bones x %2d frames: worst %.3g m\n",
                c.trial.c_str(), ToString(c.order).c_str(), c.up.c_str(), c.units.c_str(),
                c.model.num_links(), static_cast<int>(c.q.rows()), worst);
  }
  std::printf("blender: %zu imports in %.1f s\n", cases.size(), seconds);
}

// BVH files whose joints below the root carry position channels (the
// layouts of game-studio, MotionBuilder and squash-and-stretch exports, made
// by tests/support/bvh_clips.h): the pose mc-import makes of each
// (ModelFromBvh + PoseFromBvhMotion, what ImportBvh calls) puts every joint
// where Blender's own import of the file puts its bone head, within 0.1 mm in
// every frame; and the BVH mc-export writes of that pose (BvhText, three
// rotation orders) imports in Blender to the same positions.
TEST(BlenderTest, PositionChannelsBelowTheRootMatchBlendersImport) {
  if (!BlenderOnPath()) {
    GTEST_SKIP() << "blender is not on PATH: this test imports BVH files in a real client "
                    "(install it with scripts/install-deps or apt-get install blender)";
  }
  test::TempDir dir;
  struct Clip {
    std::string name;
    Model model;
    Eigen::MatrixXd q;
    std::vector<std::string> bvh_paths;  // the original, then the exports
  };
  std::vector<Clip> clips;
  const std::pair<const char*, test::BvhClipLayout> layouts[] = {
      {"game_studio", test::BvhClipLayout::kGameStudio},
      {"motion_builder", test::BvhClipLayout::kMotionBuilder},
      {"animated_everywhere", test::BvhClipLayout::kAnimatedEverywhere}};
  std::string args;
  for (const auto& [name, layout] : layouts) {
    Clip clip;
    clip.name = name;
    const std::string path = dir.File(clip.name + ".bvh");
    test::WriteTextFile(path, test::MakeBvhClip(layout, 45, 3));
    const BvhFile bvh = ReadBvhFile(path);
    clip.model = ModelFromBvh(bvh);
    clip.q = PoseFromBvhMotion(bvh, clip.model, 0.01);
    clip.bvh_paths.push_back(path);
    for (EulerOrder order : {EulerOrder::kZXY, EulerOrder::kXYZ, EulerOrder::kYZX}) {
      BvhWriteOptions options;
      options.rotation_order = order;
      const std::string exported = dir.File(clip.name + "_" + ToString(order) + ".bvh");
      test::WriteTextFile(exported, BvhText(clip.model, clip.q, bvh.frame_time_s, options));
      clip.bvh_paths.push_back(exported);
    }
    for (const std::string& bvh_path : clip.bvh_paths)
      args += " " + bvh_path + " " + bvh_path + ".csv 0.01";
    clips.push_back(std::move(clip));
  }
  const std::string script =
      (test::SourceDir() / "tests/tools/mc-export/blender_bvh_positions.py").string();
  const test::CommandResult r = test::RunCommand(
      "blender -b --factory-startup --python-exit-code 3 --python " + script + " --" + args);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  // Both worlds are Z-up with BVH +Y turned to +Z by Rx(+90 deg): no conversion.
  for (const Clip& clip : clips) {
    const auto origins = test::LinkOrigins(clip.model, clip.q);
    for (const std::string& bvh_path : clip.bvh_paths) {
      const auto positions = ReadPositions(bvh_path + ".csv");
      double worst = 0;
      for (Eigen::Index t = 0; t < clip.q.rows(); ++t) {
        for (int l = 0; l < clip.model.num_links(); ++l) {
          const auto found = positions.find({static_cast<int>(t) + 1, clip.model.link(l).name});
          ASSERT_NE(found, positions.end())
              << bvh_path << ": Blender has no bone " << clip.model.link(l).name;
          worst = std::max(worst, (found->second - origins[t][l]).norm());
        }
      }
      EXPECT_LT(worst, 1e-4) << bvh_path;
      std::printf("blender: %-45s %2d bones x %2d frames: worst %.3g m\n",
                  std::filesystem::path(bvh_path).filename().c_str(), clip.model.num_links(),
                  static_cast<int>(clip.q.rows()), worst);
    }
  }
}

}  // namespace
}  // namespace mc
