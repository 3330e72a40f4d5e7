// The OpenSim paths of the tools on small hand-written files (no shared data
// needed): mc-import model.osim, mc-export model -> MarkerSet .xml,
// mc-solve --model *.osim --ik-setup (time range, tasks) -> mc-export .mot,
// and bad input: exit 1, a message naming the element, no output.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "formats/opensim/mot_file.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

// Body a on a pin (coordinate p) at (0, 1, 0) of the ground, b on a
// CustomJoint (k: a turn about z and a spline-coupled translation along y);
// four markers on b.
std::string Model(const std::string& joint_type = "PinJoint") {
  std::string markers;
  const char* locations[] = {"0.2 0 0", "0 0.2 0", "0 0 0.2", "0.1 0.1 0.1"};
  for (int i = 0; i < 4; ++i) {
    markers += "<Marker name=\"m" + std::to_string(i) +
               "\"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>" + locations[i] +
               "</location></Marker>\n";
  }
  return "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n"
         "<Model name=\"tiny\"><BodySet><objects><Body name=\"a\"/><Body name=\"b\"/>"
         "</objects></BodySet>\n<JointSet><objects>\n<" +
         joint_type +
         " name=\"pin\"><socket_parent_frame>/ground</socket_parent_frame>"
         "<socket_child_frame>/bodyset/a</socket_child_frame><coordinates><Coordinate "
         "name=\"p\"/></coordinates></" +
         joint_type +
         ">\n<CustomJoint name=\"custom\"><socket_parent_frame>/bodyset/a</socket_parent_frame>"
         "<socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate "
         "name=\"k\"/></coordinates><SpatialTransform>"
         "<TransformAxis name=\"rotation1\"><coordinates>k</coordinates><axis>0 0 1</axis>"
         "<LinearFunction><coefficients>1 0</coefficients></LinearFunction></TransformAxis>"
         "<TransformAxis name=\"translation2\"><coordinates>k</coordinates><axis>0 1 0</axis>"
         "<SimmSpline><x>-2 -1 0 1 2</x><y>0.5 0.45 0.4 0.42 0.44</y></SimmSpline>"
         "</TransformAxis></SpatialTransform></CustomJoint>\n</objects></JointSet>\n"
         "<MarkerSet><objects>\n" +
         markers + "</objects></MarkerSet>\n</Model>\n</OpenSimDocument>\n";
}

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(OpenSimCliTest, ImportExportAndSolve) {
  test::TempDir dir;
  const std::string osim = dir.File("tiny.osim"), yaml = dir.File("tiny.yaml");
  test::WriteTextFile(osim, Model());
  test::CommandResult run =
      test::RunCommand(test::ToolPath("mc-import") + " -q " + osim + " -o " + yaml);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string model_text = Read(yaml);
  EXPECT_NE(model_text.find("coordinates: [k]"), std::string::npos) << model_text;
  EXPECT_NE(model_text.find("coupled_before"), std::string::npos) << model_text;

  const std::string xml = dir.File("markers.xml");
  run = test::RunCommand(test::ToolPath("mc-export") + " -q " + yaml + " -o " + xml);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string marker_set = Read(xml);
  EXPECT_NE(marker_set.find("<Marker name=\"m3\">"), std::string::npos) << marker_set;
  EXPECT_NE(marker_set.find("<socket_parent_frame>/bodyset/b</socket_parent_frame>"),
            std::string::npos);

  // A TRC of three frames at 10 Hz (Y-up, mm): the markers of b at p = 0,
  // k = 0 (b's origin at (0, 0.4, 0) in the ground frame), then moved by 1 mm.
  std::string trc =
      "PathFileType\t4\t(X/Y/Z)\ttiny.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\t"
      "OrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n10\t10\t3\t4\tmm\t10\t1\t3\n"
      "Frame#\tTime\tm0\t\t\tm1\t\t\tm2\t\t\tm3\t\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\tX4"
      "\tY4\tZ4\n\n";
  for (int f = 0; f < 3; ++f) {
    trc += std::to_string(f + 1) + "\t" + std::to_string(0.1 * f);
    const double xyz[4][3] = {{200, 400, 0}, {0, 600, 0}, {0, 400, 200}, {100, 500, 100}};
    for (const auto& p : xyz) {
      for (int k = 0; k < 3; ++k) trc += "\t" + std::to_string(p[k] + (k == 0 ? f : 0));
    }
    trc += "\n";
  }
  const std::string trc_path = dir.File("tiny.trc"), labels = dir.File("tiny.labels.h5");
  test::WriteTextFile(trc_path, trc);
  run = test::RunCommand(test::ToolPath("mc-import") + " -q " + trc_path + " -o " + labels);
  ASSERT_EQ(run.exit_code, 0) << run.err;

  const std::string setup = dir.File("setup.xml");
  auto write_setup = [&](const std::string& coordinate) {
    test::WriteTextFile(
        setup,
        "<OpenSimDocument Version=\"40000\"><InverseKinematicsTool><IKTaskSet><objects>"
        "<IKMarkerTask name=\"m0\"><weight>1</weight></IKMarkerTask>"
        "<IKMarkerTask name=\"m1\"><weight>1</weight></IKMarkerTask>"
        "<IKMarkerTask name=\"m2\"><weight>1</weight></IKMarkerTask>"
        "<IKMarkerTask name=\"m3\"><apply>false</apply></IKMarkerTask>"
        "<IKCoordinateTask name=\"" +
            coordinate +
            "\"><weight>1000</weight><value_type>manual_value</value_type><value>0</value>"
            "</IKCoordinateTask></objects></IKTaskSet><time_range>0.1 0.2</time_range>"
            "</InverseKinematicsTool></OpenSimDocument>");
  };
  write_setup("p");
  const std::string pose = dir.File("tiny.pose.h5"), mot = dir.File("tiny.mot");
  run = test::RunCommand(test::ToolPath("mc-solve") + " -q " + labels + " --model " + osim +
                         " --ik-setup " + setup + " -o " + pose);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = test::RunCommand(test::ToolPath("mc-export") + " -q " + pose + " -o " + mot);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Motion motion = ParseMot(Read(mot), mot);
  ASSERT_EQ(motion.time_s.size(), 2u);  // the time range's frames 2 and 3
  EXPECT_NEAR(motion.time_s[0], 0.1, 1e-9);
  ASSERT_EQ(motion.columns, (std::vector<std::string>{"p", "k"}));
  EXPECT_NEAR(motion.values(0, 0), 0, 1e-3);  // held by the coordinate task

  // An IK task naming a coordinate the model lacks.
  write_setup("nope");
  const std::string bad_pose = dir.File("bad.pose.h5");
  run = test::RunCommand(test::ToolPath("mc-solve") + " -q " + labels + " --model " + osim +
                         " --ik-setup " + setup + " -o " + bad_pose);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("IKCoordinateTask 'nope'"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(bad_pose));
}

TEST(OpenSimCliTest, UnsupportedJointIsNamedAndNothingIsWritten) {
  test::TempDir dir;
  const std::string osim = dir.File("bad.osim"), yaml = dir.File("bad.yaml");
  test::WriteTextFile(osim, Model("EllipsoidJoint"));
  const test::CommandResult run =
      test::RunCommand(test::ToolPath("mc-import") + " -q " + osim + " -o " + yaml);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("line 5"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("<EllipsoidJoint name=\"pin\">"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(yaml));
}

}  // namespace
}  // namespace mc
