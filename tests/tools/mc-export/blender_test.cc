// A real BVH client: headless Blender (Debian's 3.4) imports what mc-export
// writes, and every bone head's world position in every frame matches the
// project's forward kinematics of the model's link origins within 0.1 mm,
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

#include "core/geometry/rotation.h"
#include "tests/tools/mc-export/export_test_util.h"
#include "tools/mc-export/bvh_writer.h"

namespace mc {
namespace {

struct Case {
  std::string model_name;
  EulerOrder order;
  std::string up;
  double units_per_meter;
  Model model;
  Eigen::MatrixXd q;
  std::string bvh_path, csv_path;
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
  std::vector<Case> cases;
  const EulerOrder orders[] = {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ,
                               EulerOrder::kYZX, EulerOrder::kZXY, EulerOrder::kZYX};
  for (EulerOrder order : orders) {
    for (const char* up : {"z", "y"}) cases.push_back({"human41", order, up, 100.0});
  }
  cases.push_back({"human115", EulerOrder::kZXY, "z", 100.0});
  cases.push_back({"human115", EulerOrder::kYXZ, "y", 1000.0});
  cases.push_back({"human20", EulerOrder::kZYX, "z", 1.0});
  // parent_from_joint rotations on every link, folded into the channels
  cases.push_back({"human41+orientations", EulerOrder::kZXY, "z", 100.0});

  std::string args;
  for (size_t i = 0; i < cases.size(); ++i) {
    Case& c = cases[i];
    const bool oriented = c.model_name == "human41+orientations";
    c.model = oriented ? test::WithRandomOrientations(test::RepoModel("human41"), 11)
                       : test::RepoModel(c.model_name);
    c.q = test::Motion(c.model, 1.0, 1 + i);  // 30 frames
    BvhWriteOptions options;
    options.rotation_order = c.order;
    options.up_axis = c.up;
    options.units_per_meter = c.units_per_meter;
    c.bvh_path = dir.File("case" + std::to_string(i) + ".bvh");
    c.csv_path = dir.File("case" + std::to_string(i) + ".csv");
    test::WriteTextFile(c.bvh_path, BvhText(c.model, c.q, 1.0 / 30, options));
    char scale[32];
    std::snprintf(scale, sizeof(scale), "%.17g", 1.0 / c.units_per_meter);
    args += " " + c.bvh_path + " " + c.csv_path + " " + scale;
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
    EXPECT_LT(worst, 1e-4) << c.model_name << " " << ToString(c.order) << " up " << c.up
                           << " units/m " << c.units_per_meter;
    std::printf("blender: %-22s %s up %s units/m %-5g %3d bones x %2d frames: worst %.3g m\n",
                c.model_name.c_str(), ToString(c.order).c_str(), c.up.c_str(), c.units_per_meter,
                c.model.num_links(), static_cast<int>(c.q.rows()), worst);
  }
  std::printf("blender: %zu imports in %.1f s\n", cases.size(), seconds);
}

}  // namespace
}  // namespace mc
