// The .osim reader on small hand-written models: joint frames, every joint
// type's coordinates, a spline-coupled CustomJoint, and the messages for
// what it does not support (each names the element and its line).

#include "formats/opensim/osim_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/util/error.h"
#include "formats/opensim/ik_setup.h"
#include "formats/opensim/marker_set_xml.h"
#include "formats/opensim/mot_file.h"
#include "tests/support/expect_error.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Document(const std::string& joints, const std::string& extra = "",
                     const std::string& bodies = "<Body name=\"a\"/><Body name=\"b\"/>") {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
         "<OpenSimDocument Version=\"40000\">\n<Model name=\"test\">\n"
         "<length_units>meters</length_units>\n"
         "<BodySet><objects>" +
         bodies + "</objects></BodySet>\n<JointSet><objects>\n" + joints +
         "</objects></JointSet>\n" + extra + "</Model>\n</OpenSimDocument>\n";
}

std::string Coordinate(const std::string& name, const std::string& more = "") {
  return "<Coordinate name=\"" + name + "\"><default_value>0</default_value>" + more +
         "</Coordinate>";
}

// a hangs from the ground by a pin at (0, 1, 0); b from a by a CustomJoint
// whose coordinate k turns about z and moves along x by 0.1 k (a coupled
// LinearFunction) and along y by a spline of k.
std::string TwoBodies(
    const std::string& b_function = "<SimmSpline><x>-1 0 1 2</x><y>0 0.5 1 1.5</y></SimmSpline>") {
  return Document(
      "<PinJoint name=\"pin\">"
      "<socket_parent_frame>ground_offset</socket_parent_frame>"
      "<socket_child_frame>/bodyset/a</socket_child_frame>"
      "<coordinates>" +
          Coordinate("p", "<range>-1 1</range><clamped>true</clamped>") +
          "</coordinates>"
          "<frames><PhysicalOffsetFrame name=\"ground_offset\">"
          "<socket_parent>/ground</socket_parent><translation>0 1 0</translation>"
          "<orientation>0 0 0</orientation></PhysicalOffsetFrame></frames></PinJoint>\n"
          "<CustomJoint name=\"custom\">"
          "<socket_parent_frame>a_offset</socket_parent_frame>"
          "<socket_child_frame>/bodyset/b</socket_child_frame>"
          "<coordinates>" +
          Coordinate("k") +
          "</coordinates>"
          "<frames><PhysicalOffsetFrame name=\"a_offset\"><socket_parent>/bodyset/a</socket_parent>"
          "<translation>0.5 0 0</translation><orientation>0 0 " +
          std::string("1.5707963267948966") +
          "</orientation></PhysicalOffsetFrame></frames>"
          "<SpatialTransform>"
          "<TransformAxis name=\"rotation1\"><coordinates>k</coordinates><axis>0 0 1</axis>"
          "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction>"
          "</TransformAxis>"
          "<TransformAxis name=\"translation1\"><coordinates>k</coordinates><axis>1 0 0</axis>"
          "<LinearFunction name=\"function\"><coefficients>0.1 0</coefficients></LinearFunction>"
          "</TransformAxis>"
          "<TransformAxis name=\"translation2\"><coordinates>k</coordinates><axis>0 1 0</axis>" +
          b_function +
          "</TransformAxis>"
          "</SpatialTransform></CustomJoint>\n",
      "<MarkerSet><objects><Marker name=\"m\"><socket_parent_frame>/bodyset/b"
      "</socket_parent_frame><location>0.2 0 0</location></Marker></objects></MarkerSet>\n");
}

TEST(OsimModelTest, ReadsJointsFramesAndCoupledAxes) {
  const Model model = ParseOsimModel(TwoBodies(), "two.osim");
  ASSERT_EQ(model.num_dof(), 2);
  EXPECT_EQ(model.dof(0).name, "p");
  EXPECT_EQ(model.dof(0).lower, -1);  // clamped: the range is a limit
  EXPECT_EQ(model.dof(1).name, "k");
  EXPECT_TRUE(std::isinf(model.dof(1).upper));  // not clamped
  const Link& b = model.link(model.FindLink("b"));
  EXPECT_EQ(b.joint.coupled_before.size(), 2u);
  // By hand, in OpenSim's ground frame: a at (0, 1, 0) turned by p about z;
  // the custom joint's frame at a's (0.5, 0, 0) turned 90 deg about z; in it
  // b moves by (0.1 k, s(k), 0) then turns by k about z; the marker at b's
  // (0.2, 0, 0).
  const double p = 0.3, k = 0.5;
  Eigen::VectorXd q(2);
  q << p, k;
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  const Eigen::Matrix3d rz_p = Eigen::AngleAxisd(p, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d rz_90 =
      Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d rz_k = Eigen::AngleAxisd(k, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double spline = 0.5 + 0.5 * k;  // the knots lie on a line
  const Eigen::Vector3d in_ground =
      Eigen::Vector3d(0, 1, 0) +
      rz_p * (Eigen::Vector3d(0.5, 0, 0) +
              rz_90 * (Eigen::Vector3d(0.1 * k, spline, 0) + rz_k * Eigen::Vector3d(0.2, 0, 0)));
  EXPECT_LT((data.marker_in_world[0] - WorldFromGround() * in_ground).norm(), 1e-12);
}

TEST(OsimModelTest, EveryPredefinedJointTypeHasItsCoordinates) {
  struct Case {
    const char* type;
    int dof;
  };
  for (const Case& c : {Case{"WeldJoint", 0}, Case{"PinJoint", 1}, Case{"SliderJoint", 1},
                        Case{"UniversalJoint", 2}, Case{"BallJoint", 3}, Case{"GimbalJoint", 3},
                        Case{"PlanarJoint", 3}, Case{"FreeJoint", 6}}) {
    std::string coordinates;
    for (int i = 0; i < c.dof; ++i) coordinates += Coordinate("c" + std::to_string(i));
    const std::string text = Document(std::string("<") + c.type +
                                          " name=\"j\"><socket_parent_frame>/ground"
                                          "</socket_parent_frame><socket_child_frame>/bodyset/a"
                                          "</socket_child_frame><coordinates>" +
                                          coordinates + "</coordinates></" + c.type + ">",
                                      "", "<Body name=\"a\"/>");
    const Model model = ParseOsimModel(text, "j.osim");
    EXPECT_EQ(model.num_dof(), c.dof) << c.type;
    EXPECT_GE(model.FindLink("a"), 0) << c.type;
  }
  // A free joint: translations in the parent frame, then body-fixed X-Y-Z.
  std::string coordinates;
  for (int i = 0; i < 6; ++i) coordinates += Coordinate("c" + std::to_string(i));
  const Model model = ParseOsimModel(
      Document("<FreeJoint name=\"j\"><socket_parent_frame>/ground</socket_parent_frame>"
               "<socket_child_frame>/bodyset/a</socket_child_frame><coordinates>" +
                   coordinates + "</coordinates></FreeJoint>",
               "<MarkerSet><objects><Marker name=\"m\"><socket_parent_frame>/bodyset/a"
               "</socket_parent_frame><location>1 0 0</location></Marker></objects></MarkerSet>",
               "<Body name=\"a\"/>"),
      "free.osim");
  Eigen::VectorXd q(6);
  q << 0, kPi / 2, 0, 1, 2, 3;  // coordinates in OpenSim's order: rx ry rz tx ty tz
  Eigen::VectorXd ours(6);      // ours: tx ty tz rx ry rz
  ours << q[3], q[4], q[5], q[0], q[1], q[2];
  EXPECT_EQ(model.dof(0).name, "c3");
  KinematicsData data(model);
  ForwardKinematics(model, ours, &data);
  // Ry(90 deg) takes x to -z.
  EXPECT_LT((data.marker_in_world[0] - WorldFromGround() * Eigen::Vector3d(1, 2, 2)).norm(), 1e-12);
}

TEST(OsimModelTest, LockedCoordinateStaysAtItsDefaultInIk) {
  std::string text = TwoBodies();
  text.replace(text.find("<range>-1 1</range>"), 0, "<locked>true</locked>");
  text.replace(text.find("<default_value>0</default_value>"), 32,
               "<default_value>0.2</default_value>");
  const Model model = ParseOsimModel(text, "locked.osim");
  EXPECT_EQ(model.dof(0).lower, 0.2);
  EXPECT_EQ(model.dof(0).upper, 0.2);
  // Three markers on b; the pose they come from has p = 0.5.
  Model marked = model;
  for (int i = 1; i <= 2; ++i) {
    Marker marker;
    marker.name = "m" + std::to_string(i);
    marker.link = marked.FindLink("b");
    marker.marker_in_link = Eigen::Vector3d(0.1 * i, 0.2, -0.1 * i);
    marked.AddMarker(marker);
  }
  Eigen::VectorXd truth(2);
  truth << 0.5, 0.3;
  KinematicsData data(marked);
  ForwardKinematics(marked, truth, &data);
  MarkerPositions targets(marked.num_markers(), 3);
  for (int m = 0; m < marked.num_markers(); ++m) {
    targets.row(m) = data.marker_in_world[m].transpose();
  }
  Eigen::VectorXd q = marked.DefaultPose();
  MarkerIkWorkspace workspace(marked);
  MarkerIkSummary summary;
  SolveMarkerIk(marked, MarkerIkOptions(), targets, &q, &workspace, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_EQ(q[0], 0.2);
  EXPECT_TRUE(std::isfinite(q[1]));
}

// A weld whose child frame is offset and turned in the child body: the body
// sits at the inverse of that offset from the joint frame.
TEST(OsimModelTest, WeldWithAnOffsetChildFrame) {
  const std::string text = Document(
      "<WeldJoint name=\"w\"><socket_parent_frame>/ground</socket_parent_frame>"
      "<socket_child_frame>a_offset</socket_child_frame><frames><PhysicalOffsetFrame "
      "name=\"a_offset\"><socket_parent>/bodyset/a</socket_parent><translation>0.1 0 0"
      "</translation><orientation>0 0 1.5707963267948966</orientation></PhysicalOffsetFrame>"
      "</frames></WeldJoint>",
      "<MarkerSet><objects><Marker name=\"m\"><socket_parent_frame>/bodyset/a"
      "</socket_parent_frame><location>0.1 0 0</location></Marker></objects></MarkerSet>",
      "<Body name=\"a\"/>");
  const Model model = ParseOsimModel(text, "weld.osim");
  ASSERT_GE(model.FindLink("a"), 0);
  KinematicsData data(model);
  ForwardKinematics(model, model.DefaultPose(), &data);
  // The marker is the child frame's origin: at the ground's origin.
  EXPECT_LT(data.marker_in_world[0].norm(), 1e-12);
}

std::string ErrorOf(const std::string& text) {
  return test::ExpectInputError([&] { ParseOsimModel(text, "bad.osim"); }).what();
}

TEST(OsimModelTest, UnsupportedInputNamesTheElementAndLine) {
  EXPECT_NE(ErrorOf(TwoBodies("<GCVSpline><x>0 1</x><y>0 1</y></GCVSpline>")).find("<GCVSpline>"),
            std::string::npos);
  const std::string ellipsoid = ErrorOf(
      Document("<EllipsoidJoint name=\"e\"><socket_parent_frame>/ground</socket_parent_frame>"
               "<socket_child_frame>/bodyset/a</socket_child_frame></EllipsoidJoint>",
               "", "<Body name=\"a\"/>"));
  EXPECT_NE(ellipsoid.find("<EllipsoidJoint name=\"e\">"), std::string::npos) << ellipsoid;
  EXPECT_NE(ellipsoid.find("line 7"), std::string::npos) << ellipsoid;
  const std::string constraint = ErrorOf(
      TwoBodies().replace(TwoBodies().find("<MarkerSet>"), 0,
                          "<ConstraintSet><objects>\n<CoordinateCouplerConstraint name=\"cc\">"
                          "<isEnforced>true</isEnforced></CoordinateCouplerConstraint>"
                          "</objects></ConstraintSet>"));
  EXPECT_NE(constraint.find("<CoordinateCouplerConstraint name=\"cc\">"), std::string::npos)
      << constraint;
  std::string v3 = TwoBodies();
  v3.replace(v3.find("40000"), 5, "30000");
  EXPECT_NE(ErrorOf(v3).find("OpenSim 3"), std::string::npos);
  std::string other_joint = TwoBodies();
  other_joint.replace(other_joint.find("<coordinates>k</coordinates><axis>1 0 0"), 24,
                      "<coordinates>p</coordinates>");
  EXPECT_NE(ErrorOf(other_joint).find("not one of this joint's"), std::string::npos)
      << ErrorOf(other_joint);
  std::string unknown_body = TwoBodies();
  unknown_body.replace(unknown_body.find("/bodyset/b</socket_parent_frame>"), 10, "/bodyset/c");
  EXPECT_NE(ErrorOf(unknown_body).find("<socket_parent_frame>"), std::string::npos)
      << ErrorOf(unknown_body);
  EXPECT_NE(ErrorOf("<OpenSimDocument><Model>\n<BodySet></Model>").find("line 2"),
            std::string::npos);
  std::string units = TwoBodies();
  units.replace(units.find("meters"), 6, "millimeters");
  EXPECT_NE(ErrorOf(units).find("<length_units>"), std::string::npos);
}

// Damaged files (runs erased, characters inserted or replaced, truncated) give an
// InputError or a model, never a crash or another exception.
TEST(OsimModelTest, DamagedFilesNeverCrash) {
  const std::string original = TwoBodies();
  std::mt19937 rng(5);
  int errors = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const std::string text = test::DamageText(original, "<>/\"= 0123456789.-eE\nabcxyz", 4, rng);
    try {
      const Model model = ParseOsimModel(text, "damaged.osim");
      KinematicsData data(model);
      ForwardKinematics(model, model.DefaultPose(), &data);
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 100);
}

TEST(OsimModelTest, MarkerSetXmlReadsBackIntoTheModel) {
  const Model model = ParseOsimModel(TwoBodies(), "two.osim");
  const std::string xml = MarkerSetToOsimXml(model);
  std::string text = TwoBodies();
  const size_t begin = text.find("<MarkerSet>"), end = text.find("</MarkerSet>") + 12;
  const size_t xml_begin = xml.find("<MarkerSet"), xml_end = xml.find("</MarkerSet>") + 12;
  text.replace(begin, end - begin, xml.substr(xml_begin, xml_end - xml_begin));
  const Model again = ParseOsimModel(text, "again.osim");
  ASSERT_EQ(again.num_markers(), 1);
  EXPECT_EQ(again.marker(0).link, model.marker(0).link);
  EXPECT_EQ(again.marker(0).marker_in_link, model.marker(0).marker_in_link);
}

TEST(MotFileTest, RoundTripsAndRejectsRaggedRows) {
  Motion motion;
  motion.columns = {"a", "b_tx"};
  motion.time_s = {0, 0.5};
  motion.values.resize(2, 2);
  motion.values << 1.5, -0.25, 90, 1e-3;
  const Motion again = ParseMot(MotToText(motion), "m.mot");
  EXPECT_EQ(again.columns, motion.columns);
  EXPECT_EQ(again.time_s, motion.time_s);
  EXPECT_EQ(again.values, motion.values);
  EXPECT_TRUE(again.in_degrees);
  EXPECT_THROW(ParseMot("x\nendheader\ntime\ta\n0\t1\t2\n", "r.mot"), InputError);
}

TEST(IkSetupTest, ReadsTasksAndRejectsFromFile) {
  const std::string setup =
      "<OpenSimDocument Version=\"30000\"><InverseKinematicsTool name=\"s\">"
      "<IKTaskSet><objects><IKMarkerTask name=\"m\"><apply>false</apply><weight>3</weight>"
      "</IKMarkerTask><IKCoordinateTask name=\"c\"><apply>true</apply><weight>5</weight>"
      "<value_type>manual_value</value_type><value>0.25</value></IKCoordinateTask></objects>"
      "</IKTaskSet><time_range> 0.4 1.6</time_range></InverseKinematicsTool></OpenSimDocument>";
  const IkSetup parsed = ParseIkSetup(setup, "s.xml");
  ASSERT_EQ(parsed.marker_tasks.size(), 1u);
  EXPECT_FALSE(parsed.marker_tasks[0].apply);
  EXPECT_EQ(parsed.marker_tasks[0].weight, 3);
  ASSERT_EQ(parsed.coordinate_tasks.size(), 1u);
  EXPECT_FALSE(parsed.coordinate_tasks[0].use_default_value);
  EXPECT_EQ(parsed.coordinate_tasks[0].value, 0.25);
  EXPECT_EQ(parsed.start_time_s, 0.4);
  std::string from_file = setup;
  from_file.replace(from_file.find("manual_value"), 12, "from_file");
  EXPECT_THROW(ParseIkSetup(from_file, "s.xml"), InputError);
}

}  // namespace
}  // namespace mc
