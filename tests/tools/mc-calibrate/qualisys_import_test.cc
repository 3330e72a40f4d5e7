// Import of Qualisys .qca.txt calibration exports: the real export in
// ../shared/data/calibration against Pose2Sim's own conversion of it, the
// conventions on a camera whose projection is known by hand, and the
// reader's refusals (through the library and through `mc-calibrate import`).

#include "formats/calibration/qualisys_calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "core/geometry/camera.h"
#include "formats/calibration/toml_calibration.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

// One camera as QTM writes it; the attributes can be replaced per test.
std::string QcaText(const std::string& transform =
                        R"(<transform x="0" y="0" z="3000" r11="1" r12="0" r13="0" r21="0" )"
                        R"(r22="1" r23="0" r31="0" r32="0" r33="1"/>)",
                    const std::string& intrinsic =
                        R"(<intrinsic centerPointU="32768" centerPointV="25600" )"
                        R"(focalLengthU="64000" focalLengthV="64064" radialDistortion1="-0.064" )"
                        R"(radialDistortion2="0.128" radialDistortion3="0" skew="0" )"
                        R"(tangentalDistortion1="0.0064" tangentalDistortion2="-0.0032"/>)",
                    const std::string& camera_attributes = R"(active="1" serial="12345")") {
  return "<?xml version='1.0' encoding='ASCII'?>\n"
         "<calibration type=\"regular\">\n"
         "  <!-- a comment -->\n"
         "  <cameras>\n"
         "    <camera " +
         camera_attributes +
         " viewrotation=\"0\">\n"
         "      <fov_marker left=\"0\" top=\"0\" right=\"1023\" bottom=\"799\"/>\n"
         "      " +
         transform + "\n      " + intrinsic +
         "\n"
         "    </camera>\n"
         "  </cameras>\n"
         "</calibration>\n";
}

TEST(QualisysImport, ImportsTheSameCamerasAsPose2SimsConversion) {
  MC_REQUIRE_SHARED_DATA("calibration/pose2sim-qualisys");
  const Calibration qualisys =
      ReadQualisysCalibrationFile((shared_path / "Calib.qca.txt").string());
  const Calibration pose2sim =
      ReadTomlCalibrationFile((shared_path / "Calib_qualisys.toml").string());
  ASSERT_EQ(qualisys.cameras.size(), 4u);
  ASSERT_EQ(pose2sim.cameras.size(), 4u);
  for (size_t c = 0; c < 4; ++c) {
    const Camera& q = qualisys.cameras[c];
    const Camera& p = pose2sim.cameras[c];
    SCOPED_TRACE(p.id);
    EXPECT_EQ(q.id, p.id);
    EXPECT_EQ(q.width, 1088);
    EXPECT_EQ(q.height, 1920);
    EXPECT_EQ(q.width, p.width);
    EXPECT_EQ(q.height, p.height);
    // Pose2Sim writes ~16 significant digits: rounding only.
    EXPECT_LT((q.CenterInWorld() - p.CenterInWorld()).norm(), 1e-9);
    const Eigen::AngleAxisd difference(q.world_from_camera.RotationMatrix().transpose() *
                                       p.world_from_camera.RotationMatrix());
    EXPECT_LT(difference.angle(), 1e-9);
    const Eigen::Matrix<double, 9, 1> qi = q.intrinsics.ToVector(), pi = p.intrinsics.ToVector();
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(qi[i], pi[i], 1e-9 * pi[i]) << "intrinsic " << i;
    for (int i = 4; i < 9; ++i) EXPECT_NEAR(qi[i], pi[i], 1e-12) << "distortion " << i;
  }
  // And the camera sees what Pose2Sim's camera sees: a point 3 m in front.
  for (size_t c = 0; c < 4; ++c) {
    const Camera& p = pose2sim.cameras[c];
    const Eigen::Vector3d point = p.world_from_camera * Eigen::Vector3d(0.2, -0.3, 3.0);
    Eigen::Vector2d from_qualisys, from_pose2sim;
    ASSERT_TRUE(ProjectToPixel(qualisys.cameras[c], point, &from_qualisys));
    ASSERT_TRUE(ProjectToPixel(p, point, &from_pose2sim));
    EXPECT_LT((from_qualisys - from_pose2sim).norm(), 1e-6);
  }
}

TEST(QualisysImport, ConventionsOnACameraLookingDown) {
  // r = identity: Qualisys' camera z points backwards (world +z), y up (world
  // +y), so the camera at 3 m height looks straight down with image y along
  // world -y.
  const Calibration calibration = ParseQualisysCalibration(QcaText(), "down.qca.txt");
  ASSERT_EQ(calibration.cameras.size(), 1u);
  const Camera& camera = calibration.cameras[0];
  EXPECT_EQ(camera.id, "cam_12345");
  EXPECT_EQ(camera.serial, "12345");
  EXPECT_EQ(camera.width, 1024);
  EXPECT_EQ(camera.height, 800);
  EXPECT_DOUBLE_EQ(camera.intrinsics.fx, 1000);
  EXPECT_DOUBLE_EQ(camera.intrinsics.fy, 1001);
  EXPECT_DOUBLE_EQ(camera.intrinsics.cx, 512);
  EXPECT_DOUBLE_EQ(camera.intrinsics.cy, 400);
  EXPECT_DOUBLE_EQ(camera.intrinsics.k1, -0.001);
  EXPECT_DOUBLE_EQ(camera.intrinsics.k2, 0.002);
  EXPECT_DOUBLE_EQ(camera.intrinsics.p1, 0.0001);
  EXPECT_DOUBLE_EQ(camera.intrinsics.p2, -0.00005);
  EXPECT_LT((camera.CenterInWorld() - Eigen::Vector3d(0, 0, 3)).norm(), 1e-12);
  const Eigen::Vector3d in_camera = camera.camera_from_world() * Eigen::Vector3d(0.3, 0.6, 0);
  EXPECT_LT((in_camera - Eigen::Vector3d(0.3, -0.6, 3)).norm(), 1e-12);

  QualisysImportOptions raw;
  raw.raw_distortion = true;
  const Camera kept = ParseQualisysCalibration(QcaText(), "down.qca.txt", raw).cameras[0];
  EXPECT_DOUBLE_EQ(kept.intrinsics.k1, -0.064);
  EXPECT_DOUBLE_EQ(kept.intrinsics.p2, -0.0032);
}

TEST(QualisysImport, PrincipalPointIsRelativeToTheMarkerWindowAndInactiveCamerasAreLeftOut) {
  std::string text = QcaText();
  text.replace(text.find(R"(left="0" top="0")"), 16, R"(left="100" top="50")");
  const Camera camera = ParseQualisysCalibration(text, "window.qca.txt").cameras[0];
  EXPECT_EQ(camera.width, 924);
  EXPECT_EQ(camera.height, 750);
  EXPECT_DOUBLE_EQ(camera.intrinsics.cx, 412);
  EXPECT_DOUBLE_EQ(camera.intrinsics.cy, 350);

  const std::string one = QcaText();
  const size_t begin = one.find("    <camera "), end = one.find("  </cameras>");
  const std::string block = one.substr(begin, end - begin);
  std::string inactive = block;
  const std::string active = R"(active="1" serial="12345")";
  inactive.replace(inactive.find(active), active.size(), R"(active="0" serial="99999")");
  std::string two = one;
  two.insert(end, inactive);
  const Calibration calibration = ParseQualisysCalibration(two, "two.qca.txt");
  ASSERT_EQ(calibration.cameras.size(), 1u);
  EXPECT_EQ(calibration.cameras[0].serial, "12345");

  // A byte order mark (some Windows editors write one) is not content.
  const std::string bom = "\xEF\xBB\xBF" + one;
  EXPECT_TRUE(LooksLikeXml(bom));
  EXPECT_FALSE(LooksLikeXml("[cam_01]\nname = \"a\"\n"));
  EXPECT_EQ(ParseQualisysCalibration(bom, "bom.qca.txt").cameras.size(), 1u);
}

TEST(QualisysImport, BadFilesNameTheFileTheLineAndTheElement) {
  struct Case {
    std::string text;
    std::string line;
    std::string words;
  };
  const std::string good = QcaText();
  std::string no_intrinsic = good;
  no_intrinsic.erase(no_intrinsic.find("<intrinsic"),
                     no_intrinsic.find("/>", no_intrinsic.find("<intrinsic")) + 2 -
                         no_intrinsic.find("<intrinsic"));
  std::string unclosed = good;
  unclosed.erase(unclosed.find("    </camera>"), 14);
  std::string mismatched = good;
  mismatched.replace(mismatched.find("</cameras>"), 10, "</camera>");
  const std::vector<Case> cases = {
      {no_intrinsic, "line 5", "has no <intrinsic>"},
      {QcaText(R"(<transform x="0" y="0" r11="1" r12="0" r13="0" r21="0" r22="1" r23="0" )"
               R"(r31="0" r32="0" r33="1"/>)"),
       "line 7", "<transform> has no attribute 'z'"},
      {QcaText(R"(<transform x="0" y="zero" z="3000" r11="1" r12="0" r13="0" r21="0" r22="1" )"
               R"(r23="0" r31="0" r32="0" r33="1"/>)"),
       "line 7", "is not a finite number"},
      {QcaText(R"(<transform x="0" y="0" z="3000" r11="1" r12="0.5" r13="0" r21="0" r22="1" )"
               R"(r23="0" r31="0" r32="0" r33="1"/>)"),
       "line 7", "not a rotation matrix"},
      {QcaText(R"(<transform x="0" y="0" z="3000" r11="1" r12="0" r13="0" r21="0" r22="1" )"
               R"(r23="0" r31="0" r32="0" r33="-1"/>)"),
       "line 7", "not a rotation matrix"},
      {QcaText(R"(<transform x="0" y="0" z="3000" r11="1" r12="0" r13="0" r21="0" r22="1" )"
               R"(r23="0" r31="0" r32="0" r33="1"/>)",
               R"(<intrinsic centerPointU="1" centerPointV="1" focalLengthU="64000" )"
               R"(focalLengthV="64000" radialDistortion1="0" radialDistortion2="0" skew="3" )"
               R"(tangentalDistortion1="0" tangentalDistortion2="0"/>)"),
       "line 8", "non-zero skew"},
      {unclosed, "line 9", "</cameras> closes <camera> (opened on line 5)"},
      {mismatched, "line 10", "</camera> closes <cameras>"},
      {good.substr(0, good.find("<cameras>")) + "<cameras>", "line 4", "never closed"},
      {"", "line 1", "no root element"},
      {"<calibration><cameras/></calibration>", "line 1", "no active <camera>"},
      {"<other/>", "line 1", "not <calibration>"},
      {"<calibration a=\"1\" a=\"2\"/>", "line 1", "the attribute 'a' twice"},
      {"<calibration a=1/>", "line 1", "must be quoted"},
      {"<calibration a=\"&bogus;\"/>", "line 1", "unknown entity"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.words);
    const InputError error =
        test::ExpectInputError([&] { ParseQualisysCalibration(c.text, "studio.qca.txt"); });
    EXPECT_EQ(error.file(), "studio.qca.txt");
    EXPECT_EQ(error.place(), c.line);
    EXPECT_CONTAINS(error.problem(), c.words);
    EXPECT_FALSE(error.remedy().empty());
  }
  // Camera errors name the camera.
  const InputError named =
      test::ExpectInputError([&] { ParseQualisysCalibration(no_intrinsic, "studio.qca.txt"); });
  EXPECT_CONTAINS(named.problem(), "camera 1 (serial 12345)");
}

TEST(QualisysImport, DamagedFilesAreRefusedOrReadNeverCrash) {
  std::mt19937 rng(11);
  const std::string good = QcaText();
  int refused = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::string damaged = test::DamageText(good, "<>/=\"'&;# x1.-e", 4, rng);
    try {
      const Calibration calibration = ParseQualisysCalibration(damaged, "damaged.qca.txt");
      for (const Camera& camera : calibration.cameras) {
        EXPECT_GT(camera.intrinsics.fx, 0);
        EXPECT_GT(camera.width, 0);
      }
    } catch (const InputError& error) {
      EXPECT_EQ(error.file(), "damaged.qca.txt");
      ++refused;
    }
  }
  EXPECT_GT(refused, 100);
}

// `mc-calibrate export --to toml`: Pose2Sim's layout, read back exactly by the
// TOML importer; on the shared export it reproduces Pose2Sim's own numbers.
TEST(QualisysImport, ExportsToTomlThatReadsBack) {
  Calibration calibration = ParseQualisysCalibration(QcaText(), "down.qca.txt");
  Camera second = calibration.cameras[0];
  second.id = "side cam";  // not a TOML bare key
  second.intrinsics.k3 = 0.01;
  second.world_from_camera.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d(1, -2, 3).normalized()));
  second.world_from_camera.translation = Eigen::Vector3d(-1.5, 2.25, 0.75);
  calibration.cameras.push_back(second);
  const std::string toml = CalibrationToToml(calibration);
  EXPECT_CONTAINS(toml, "[side_cam]");
  EXPECT_CONTAINS(toml, "name = \"side cam\"");
  const Calibration back = ParseTomlCalibration(toml, "back.toml");
  ASSERT_EQ(back.cameras.size(), 2u);
  for (size_t c = 0; c < 2; ++c) {
    const Camera& a = calibration.cameras[c];
    const Camera& b = back.cameras[c];
    EXPECT_EQ(b.id, a.id);
    EXPECT_EQ(b.width, a.width);
    EXPECT_EQ(b.height, a.height);
    EXPECT_LT((a.intrinsics.ToVector() - b.intrinsics.ToVector()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((a.CenterInWorld() - b.CenterInWorld()).norm(), 1e-12);
    EXPECT_LT(a.world_from_camera.rotation.angularDistance(b.world_from_camera.rotation), 1e-12);
  }
}

TEST(QualisysImport, ExportOfTheSharedExportMatchesPose2SimsToml) {
  MC_REQUIRE_SHARED_DATA("calibration/pose2sim-qualisys");
  const Calibration qualisys =
      ReadQualisysCalibrationFile((shared_path / "Calib.qca.txt").string());
  const Calibration again = ParseTomlCalibration(CalibrationToToml(qualisys), "again.toml");
  const Calibration pose2sim =
      ReadTomlCalibrationFile((shared_path / "Calib_qualisys.toml").string());
  ASSERT_EQ(again.cameras.size(), pose2sim.cameras.size());
  for (size_t c = 0; c < pose2sim.cameras.size(); ++c) {
    EXPECT_LT((again.cameras[c].CenterInWorld() - pose2sim.cameras[c].CenterInWorld()).norm(),
              1e-9);
    EXPECT_LT(again.cameras[c].world_from_camera.rotation.angularDistance(
                  pose2sim.cameras[c].world_from_camera.rotation),
              1e-9);
  }
}

TEST(QualisysImport, ToolImportsAnExportAndRefusesABrokenOne) {
  test::TempDir dir;
  const std::string good = dir.File("good.qca.txt"), bad = dir.File("bad.qca.txt");
  test::WriteTextFile(good, QcaText());
  std::string broken = QcaText();
  broken.erase(broken.find("<intrinsic"), 10);
  test::WriteTextFile(bad, broken);
  const std::string tool = test::ToolPath("mc-calibrate");
  const test::CommandResult ok =
      test::RunCommand(tool + " import " + good + " -o " + dir.File("ok.yaml"));
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const Calibration written = ReadCalibrationFile(dir.File("ok.yaml"));
  ASSERT_EQ(written.cameras.size(), 1u);
  EXPECT_DOUBLE_EQ(written.cameras[0].intrinsics.fx, 1000);

  const test::CommandResult refused =
      test::RunCommand(tool + " import " + bad + " -o " + dir.File("bad.yaml"));
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_CONTAINS(refused.err, "bad.qca.txt");
  EXPECT_CONTAINS(refused.err, "line 5: camera 1 (serial 12345) has no <intrinsic>");
  EXPECT_FALSE(std::filesystem::exists(dir.File("bad.yaml")));

  // And back out as TOML.
  const test::CommandResult exported =
      test::RunCommand(tool + " export " + dir.File("ok.yaml") + " -o " + dir.File("ok.toml"));
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_DOUBLE_EQ(ReadTomlCalibrationFile(dir.File("ok.toml")).cameras[0].intrinsics.fx, 1000);
  const test::CommandResult wrong = test::RunCommand(tool + " export " + dir.File("ok.yaml") +
                                                     " -o " + dir.File("x.xml") + " --to xml");
  EXPECT_EQ(wrong.exit_code, 2);
}

}  // namespace
}  // namespace mc
