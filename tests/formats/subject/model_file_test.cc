#include "formats/subject/model_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::ExpectInputError;
using test::LineOf;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const std::string kFile = "subject.yaml";

// A valid model with every feature of the schema.
const std::string kModel = R"(format: mc.model
format_version: 1
name: test_subject
angle_unit: deg
links:
  - name: pelvis
    joint: free
    default: [0, 0, 0.95, 0, 0, 90]
    capsule: {start: [0, -0.1, 0], end: [0, 0.1, 0], radius: 0.11}
  - name: hip_l
    parent: pelvis
    joint: ball
    offset: [0, 0.09, -0.07]
    orientation: [0, 0, 30]
    limits: [[-120, 45], [-45, 45], [-30, 60]]
  - name: knee_l
    parent: hip_l
    joint: hinge
    axis: [0, 2, 0]
    offset: [0, 0, -0.42]
    limits: [[0, 150]]
  - name: wrist_l
    parent: knee_l
    joint: universal
    axis: [0, 1, 0]
    axis2: [1, 0, 0]
  - name: slide
    parent: pelvis
    joint: slider
    axis: [0, 0, 1]
    limits: [[-0.1, .inf]]
    default: [0.05]
  - name: tool
    parent: slide
    joint: fixed
    offset: [0.1, 0, 0]
markers:
  - {name: LASI, link: pelvis, offset: [0.06, 0.12, 0.02], weight: 2.0}
  - {name: LKNE, link: knee_l, offset: [0, 0.05, 0]}
)";

// kModel with its first `from` replaced by `to`.
std::string Edit(const std::string& from, const std::string& to) {
  return test::ReplaceFirst(kModel, from, to);
}

void ExpectModelError(const std::string& text, const std::string& needle,
                      const std::vector<std::string>& words) {
  ExpectInputError([&] { ParseModelYaml(text, kFile); }, kFile, LineOf(text, needle), words);
}

void ExpectSameModel(const Model& a, const Model& b, double tolerance) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_EQ(a.num_links(), b.num_links());
  ASSERT_EQ(a.num_dof(), b.num_dof());
  ASSERT_EQ(a.num_markers(), b.num_markers());
  for (int i = 0; i < a.num_links(); ++i) {
    const Link& x = a.link(i);
    const Link& y = b.link(i);
    SCOPED_TRACE(x.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.joint.type, y.joint.type);
    EXPECT_EQ(x.first_dof, y.first_dof);
    EXPECT_LE((x.joint.axis - y.joint.axis).norm(), tolerance);
    EXPECT_LE((x.joint.axis2 - y.joint.axis2).norm(), tolerance);
    EXPECT_LE((x.parent_from_joint.translation - y.parent_from_joint.translation).norm(),
              tolerance);
    EXPECT_LE((x.parent_from_joint.RotationMatrix() - y.parent_from_joint.RotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              tolerance);
    EXPECT_LE((x.capsule.start - y.capsule.start).norm(), tolerance);
    EXPECT_LE((x.capsule.end - y.capsule.end).norm(), tolerance);
    EXPECT_NEAR(x.capsule.radius, y.capsule.radius, tolerance);
  }
  for (int i = 0; i < a.num_dof(); ++i) {
    const Dof& x = a.dof(i);
    const Dof& y = b.dof(i);
    SCOPED_TRACE(x.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.rotational, y.rotational);
    EXPECT_NEAR(x.default_value, y.default_value, tolerance);
    for (auto [p, q] : {std::pair{x.lower, y.lower}, std::pair{x.upper, y.upper}}) {
      if (std::isinf(p)) {
        EXPECT_EQ(p, q);
      } else {
        EXPECT_NEAR(p, q, tolerance);
      }
    }
  }
  for (int i = 0; i < a.num_markers(); ++i) {
    EXPECT_EQ(a.marker(i).name, b.marker(i).name);
    EXPECT_EQ(a.marker(i).link, b.marker(i).link);
    EXPECT_LE((a.marker(i).marker_in_link - b.marker(i).marker_in_link).norm(), tolerance);
    EXPECT_NEAR(a.marker(i).weight, b.marker(i).weight, tolerance);
  }
}

TEST(ModelFile, ParsesEveryFeature) {
  const Model m = ParseModelYaml(kModel, kFile);
  EXPECT_EQ(m.name, "test_subject");
  ASSERT_EQ(m.num_links(), 6);
  EXPECT_EQ(m.num_dof(), 6 + 3 + 1 + 2 + 1 + 0);
  EXPECT_EQ(m.link(0).parent, -1);
  EXPECT_EQ(m.link(1).parent, 0);
  EXPECT_EQ(m.link(5).parent, m.FindLink("slide"));
  EXPECT_EQ(m.link(2).joint.type, JointType::kHinge);
  EXPECT_TRUE(m.link(2).joint.axis.isApprox(Eigen::Vector3d::UnitY()));  // normalised
  EXPECT_EQ(m.link(3).joint.type, JointType::kUniversal);
  EXPECT_TRUE(m.link(3).joint.axis2.isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(m.link(1).parent_from_joint.translation.isApprox(Eigen::Vector3d(0, 0.09, -0.07)));
  // orientation [0, 0, 30] deg: Rz(30 deg).
  const Eigen::Matrix3d rz30 = Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitZ()).matrix();
  EXPECT_LT((m.link(1).parent_from_joint.RotationMatrix() - rz30).norm(), 1e-14);
  // Defaults: translations in metres, angles converted from degrees.
  EXPECT_DOUBLE_EQ(m.dof(2).default_value, 0.95);
  EXPECT_DOUBLE_EQ(m.dof(5).default_value, 90 * kDeg);
  EXPECT_FALSE(m.dof(2).rotational);
  // Limits.
  const int hip = m.link(1).first_dof;
  EXPECT_EQ(m.dof(hip).name, "hip_l.rx");
  EXPECT_DOUBLE_EQ(m.dof(hip).lower, -120 * kDeg);
  EXPECT_DOUBLE_EQ(m.dof(hip).upper, 45 * kDeg);
  EXPECT_DOUBLE_EQ(m.dof(hip + 2).upper, 60 * kDeg);
  EXPECT_DOUBLE_EQ(m.dof(m.link(2).first_dof).upper, 150 * kDeg);
  const Dof& slide = m.dof(m.link(4).first_dof);
  EXPECT_EQ(slide.name, "slide.d");
  EXPECT_DOUBLE_EQ(slide.lower, -0.1);  // metres, not converted
  EXPECT_TRUE(std::isinf(slide.upper));
  EXPECT_DOUBLE_EQ(slide.default_value, 0.05);
  EXPECT_TRUE(std::isinf(m.dof(0).lower));  // no limits given
  // Capsule and markers.
  EXPECT_DOUBLE_EQ(m.link(0).capsule.radius, 0.11);
  EXPECT_TRUE(m.link(0).capsule.end.isApprox(Eigen::Vector3d(0, 0.1, 0)));
  ASSERT_EQ(m.num_markers(), 2);
  EXPECT_EQ(m.marker(0).name, "LASI");
  EXPECT_EQ(m.marker(0).link, 0);
  EXPECT_DOUBLE_EQ(m.marker(0).weight, 2.0);
  EXPECT_DOUBLE_EQ(m.marker(1).weight, 1.0);
  EXPECT_EQ(m.marker(1).link, 2);
}

TEST(ModelFile, RadiansAndMinorVersionsAreRead) {
  std::string text = Edit("angle_unit: deg", "angle_unit: rad");
  text.replace(text.find("format_version: 1"), 17, "format_version: 1.7");
  text.replace(text.find("[0, 0, 0.95, 0, 0, 90]"), 22, "[0, 0, 0.95, 0, 0, 1.5]");
  text.replace(text.find("[[-120, 45], [-45, 45], [-30, 60]]"), 34, "[[-1, 1], [-1, 1], [-1, 1]]");
  text.replace(text.find("[[0, 150]]"), 10, "[[0, 2.5]]");
  text.replace(text.find("orientation: [0, 0, 30]"), 23, "orientation: [0, 0, 0.5]");
  const Model m = ParseModelYaml(text, kFile);
  EXPECT_DOUBLE_EQ(m.dof(5).default_value, 1.5);
  EXPECT_DOUBLE_EQ(m.dof(m.link(2).first_dof).upper, 2.5);
  EXPECT_NEAR(LogSO3(m.link(1).parent_from_joint.RotationMatrix()).z(), 0.5, 1e-15);
}

TEST(ModelFile, RoundTripIsExact) {
  const Model m = ParseModelYaml(kModel, kFile);
  const std::string yaml = ModelToYaml(m);
  const Model back = ParseModelYaml(yaml, "round_trip.yaml");
  ExpectSameModel(m, back, 1e-12);
  // Nothing drifts over repeated round trips.
  Model again = back;
  for (int i = 0; i < 5; ++i) again = ParseModelYaml(ModelToYaml(again), "again.yaml");
  ExpectSameModel(m, again, 1e-12);
}

TEST(ModelFile, DecoysAreReadWrittenAndCheckedButAreNoMarkers) {
  const Model m = ParseModelYaml(kModel, kFile);
  const std::string text =
      ModelToYaml(m) +
      DecoysToYaml(m, {Marker{"decoy1", m.FindLink("knee_l"), {0.01, -0.02, 0.03}, 0}});
  EXPECT_CONTAINS(text, "decoys:\n  - {name: decoy1, link: knee_l, offset: [0.01, -0.02, 0.03]}");
  const Model back = ParseModelYaml(text, "with_decoys.yaml");
  ExpectSameModel(m, back, 1e-12);  // the markers alone
  const std::vector<Marker> decoys = ParseModelDecoys(text, "with_decoys.yaml", back);
  ASSERT_EQ(decoys.size(), 1u);
  EXPECT_EQ(decoys[0].name, "decoy1");
  EXPECT_EQ(decoys[0].link, m.FindLink("knee_l"));
  EXPECT_NEAR((decoys[0].marker_in_link - Eigen::Vector3d(0.01, -0.02, 0.03)).norm(), 0, 1e-15);
  EXPECT_TRUE(ParseModelDecoys(kModel, kFile, m).empty());
  EXPECT_EQ(DecoysToYaml(m, {}), "");
  // A decoy on an unknown link is an error of the model file.
  const std::string bad =
      ModelToYaml(m) + "decoys:\n  - {name: d, link: knee_r, offset: [0, 0, 0]}\n";
  ExpectInputError([&] { ParseModelYaml(bad, kFile); }, kFile, LineOf(bad, "name: d,"),
                   {"marker 'd' is on unknown link 'knee_r'", "did you mean 'knee_l'"});
}

TEST(ModelFile, RoundTripOfAnArbitraryModel) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  auto random_vector = [&] { return Eigen::Vector3d(u(rng), u(rng), u(rng)); };
  Model m;
  m.name = "odd: name #1";  // needs quoting
  const JointType types[] = {JointType::kFree,  JointType::kBall,   JointType::kUniversal,
                             JointType::kHinge, JointType::kSlider, JointType::kFixed};
  for (int i = 0; i < 24; ++i) {
    Link link;
    link.name = i == 3   ? "null"
                : i == 4 ? "with space"
                : i == 5 ? "1.5"
                         : "link_" + std::to_string(i);
    link.parent = i == 0 ? -1 : static_cast<int>(rng() % i);
    link.joint.type = i == 0 ? JointType::kFree : types[1 + rng() % 5];
    link.joint.axis = random_vector().normalized();
    link.joint.axis2 = link.joint.axis.cross(random_vector()).normalized();
    link.parent_from_joint =
        Rigid3d(Eigen::Matrix3d(ExpSO3(random_vector() * 3)), random_vector() * 0.3);
    if (i % 3 == 0) {
      link.capsule.start = random_vector() * 0.1;
      link.capsule.end = random_vector() * 0.1;
      link.capsule.radius = 0.05 * (1 + u(rng));
    }
    if (link.joint.type != JointType::kUniversal && link.joint.type != JointType::kHinge &&
        link.joint.type != JointType::kSlider) {
      link.joint.axis = Eigen::Vector3d::UnitZ();  // not part of these joints
      link.joint.axis2 = Eigen::Vector3d::UnitX();
    } else if (link.joint.type != JointType::kUniversal) {
      link.joint.axis2 = Eigen::Vector3d::UnitX();
    }
    const int index = m.AddLink(link);
    for (int k = 0; k < m.link(index).num_dof; ++k) {
      Dof& dof = m.mutable_dof(m.link(index).first_dof + k);
      const double a = u(rng), b = u(rng);
      if (k % 2 == 0) {  // half bounded, half partly infinite
        dof.lower = std::min(a, b);
        dof.upper = std::max(a, b);
      } else {
        dof.upper = std::max(a, b);
      }
      dof.default_value =
          0.5 * (std::max(a, b) + (k % 2 == 0 ? std::min(a, b) : std::max(a, b) - 1));
    }
  }
  for (int i = 0; i < 30; ++i) {
    Marker marker;
    marker.name = i == 0 ? "Male:LASI" : "M" + std::to_string(i);
    marker.link = static_cast<int>(rng() % m.num_links());
    marker.marker_in_link = random_vector() * 0.1;
    marker.weight = i % 4 == 0 ? 1.0 : 0.5 + u(rng) * 0.4;
    m.AddMarker(marker);
  }
  const std::string yaml = ModelToYaml(m);
  const Model back = ParseModelYaml(yaml, "random.yaml");
  ExpectSameModel(m, back, 1e-12);
  EXPECT_EQ(back.link(3).name, "null");
  EXPECT_EQ(back.link(5).name, "1.5");
  EXPECT_EQ(back.marker(0).name, "Male:LASI");
}

TEST(ModelFile, ReadAndWriteFiles) {
  test::TempDir dir;
  const Model m = ParseModelYaml(kModel, kFile);
  const std::string path = dir.File("model.yaml");
  WriteModelFile(path, m);
  ExpectSameModel(m, ReadModelFile(path), 1e-12);
  // Only the file itself is left (the temporary was renamed).
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
  // A missing file names the path.
  const std::string missing = dir.File("absent.yaml");
  try {
    ReadModelFile(missing);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), missing);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  // Errors found when reading a file name the file.
  const std::string bad = dir.File("bad.yaml");
  const std::string text = Edit("parent: hip_l", "parent: torso");
  test::WriteTextFile(bad, text);
  ExpectInputError([&] { ReadModelFile(bad); }, bad, LineOf(text, "torso"), {"torso"});
}

// --- Every mistake of SPEC.md's list: file, line and the key words. ---

TEST(ModelFileErrors, UnknownParent) {
  ExpectModelError(Edit("parent: hip_l", "parent: torso"), "torso",
                   {"unknown parent link 'torso'", "knee_l"});
}

TEST(ModelFileErrors, UnknownParentSuggestsTheNearestName) {
  ExpectModelError(Edit("parent: hip_l", "parent: hip_k"), "hip_k",
                   {"unknown parent link 'hip_k'", "did you mean 'hip_l'"});
}

TEST(ModelFileErrors, ParentDefinedAfterChild) {
  // knee_l hangs from wrist_l, which comes later (and hangs from knee_l: a
  // cycle); tool hangs from slide: move tool above slide instead.
  std::string text = kModel;
  const size_t slide = text.find("  - name: slide");
  const size_t tool = text.find("  - name: tool");
  const size_t markers = text.find("markers:");
  const std::string slide_block = text.substr(slide, tool - slide);
  const std::string tool_block = text.substr(tool, markers - tool);
  text.replace(slide, markers - slide, tool_block + slide_block);
  ExpectModelError(text, "parent: slide",
                   {"parent link 'slide'", "'tool'", "defined after it",
                    "at line " + std::to_string(LineOf(text, "name: slide"))});
}

TEST(ModelFileErrors, Cycle) {
  // hip_l's parent becomes wrist_l, which descends from hip_l.
  const std::string text =
      Edit("parent: pelvis\n    joint: ball", "parent: wrist_l\n    joint: ball");
  ExpectModelError(text, "parent: wrist_l",
                   {"cycle", "'hip_l' -> 'wrist_l' -> 'knee_l' -> 'hip_l'"});
}

TEST(ModelFileErrors, OwnParent) {
  ExpectModelError(Edit("parent: knee_l", "parent: wrist_l"), "parent: wrist_l",
                   {"'wrist_l' is its own parent", "cycle"});
}

TEST(ModelFileErrors, DuplicateLinkName) {
  const std::string text = Edit("name: wrist_l", "name: hip_l");
  // The line of the second 'name: hip_l'.
  const int first = LineOf(kModel, "name: hip_l");
  const int second = LineOf(kModel, "name: wrist_l");
  ExpectInputError([&] { ParseModelYaml(text, kFile); }, kFile, second,
                   {"duplicate link name 'hip_l'", "line " + std::to_string(first)});
}

TEST(ModelFileErrors, DuplicateMarkerName) {
  const std::string text = Edit("{name: LKNE", "{name: LASI");
  const int second = LineOf(kModel, "LKNE");
  ExpectInputError(
      [&] { ParseModelYaml(text, kFile); }, kFile, second,
      {"duplicate marker name 'LASI'", "line " + std::to_string(LineOf(kModel, "LASI"))});
}

TEST(ModelFileErrors, ZeroAxis) {
  ExpectModelError(Edit("axis: [0, 2, 0]", "axis: [0, 0, 0]"), "axis: [0, 0, 0]",
                   {"'axis' of link 'knee_l' is the zero vector"});
}

TEST(ModelFileErrors, MarkerOnUnknownLink) {
  ExpectModelError(Edit("link: knee_l", "link: knee_r"), "knee_r",
                   {"marker 'LKNE' is on unknown link 'knee_r'", "did you mean 'knee_l'"});
}

TEST(ModelFileErrors, MissingJoint) {
  const std::string text = Edit("    joint: hinge\n", "");
  ExpectModelError(text, "name: knee_l", {"link 'knee_l' has no 'joint'"});
}

TEST(ModelFileErrors, MissingLinkName) {
  const std::string text = Edit("  - name: tool\n    parent: slide", "  - parent: slide");
  ExpectModelError(text, "parent: slide", {"link 6 has no 'name'"});
}

TEST(ModelFileErrors, MissingAxis) {
  ExpectModelError(Edit("    axis: [0, 0, 1]\n", ""), "name: slide", {"'slide' has no 'axis'"});
}

TEST(ModelFileErrors, MissingLinks) {
  const std::string text = "format: mc.model\nformat_version: 1\nname: x\n";
  ExpectInputError([&] { ParseModelYaml(text, kFile); }, kFile, 1, {"has no 'links'"});
}

TEST(ModelFileErrors, MissingMarkerOffset) {
  ExpectModelError(Edit(", offset: [0, 0.05, 0]}", "}"), "LKNE", {"marker 'LKNE' has no 'offset'"});
}

TEST(ModelFileErrors, WrongTypeOffset) {
  ExpectModelError(Edit("offset: [0, 0, -0.42]", "offset: {x: 1}"), "offset: {x: 1}",
                   {"'offset' of link 'knee_l' must be a list of 3 numbers"});
}

TEST(ModelFileErrors, WrongTypeNotANumber) {
  ExpectModelError(Edit("offset: [0, 0, -0.42]", "offset: [0, 0, -0.42m]"), "-0.42m",
                   {"must be a number", "'-0.42m'"});
}

TEST(ModelFileErrors, WrongTypeName) {
  ExpectModelError(Edit("name: knee_l", "name: [knee_l]"), "[knee_l]", {"must be a text value"});
}

TEST(ModelFileErrors, WrongNumberOfOffsetValues) {
  ExpectModelError(Edit("offset: [0, 0, -0.42]", "offset: [0, -0.42]"), "[0, -0.42]",
                   {"'offset' of link 'knee_l' has 2 values; it needs 3"});
}

TEST(ModelFileErrors, WrongNumberOfLimits) {
  ExpectModelError(
      Edit("[[-120, 45], [-45, 45], [-30, 60]]", "[[-120, 45], [-45, 45]]"),
      "[[-120, 45], [-45, 45]]",
      {"'limits' of link 'hip_l' has 2 values", "ball joint has 3 coordinates", "rx, ry, rz"});
}

TEST(ModelFileErrors, WrongNumberOfDefaults) {
  ExpectModelError(Edit("[0, 0, 0.95, 0, 0, 90]", "[0, 0, 0.95]"), "[0, 0, 0.95]",
                   {"'default' of link 'pelvis' has 3 values", "free joint has 6 coordinates"});
}

TEST(ModelFileErrors, LimitIsNotAPair) {
  ExpectModelError(Edit("[[0, 150]]", "[[0, 150, 3]]"), "[[0, 150, 3]]",
                   {"limit 1 of link 'knee_l' (knee_l.angle) must be a pair"});
}

TEST(ModelFileErrors, LowerAboveUpper) {
  ExpectModelError(Edit("[-45, 45], [-30, 60]", "[45, -45], [-30, 60]"), "[45, -45]",
                   {"lower limit 45 is above upper limit -45", "hip_l.ry"});
}

TEST(ModelFileErrors, DefaultOutsideLimits) {
  ExpectModelError(Edit("limits: [[0, 150]]", "limits: [[10, 150]]"), "[[10, 150]]",
                   {"default of knee_l.angle (0) lies outside its limits [10, 150]"});
}

TEST(ModelFileErrors, SecondRoot) {
  const std::string text = Edit("    parent: slide\n", "");
  ExpectModelError(text, "name: tool",
                   {"second root", "'tool' has no parent", "'pelvis'",
                    "line " + std::to_string(LineOf(kModel, "name: pelvis"))});
}

TEST(ModelFileErrors, UnknownJointType) {
  ExpectModelError(
      Edit("joint: hinge", "joint: revolute"), "revolute",
      {"unknown joint type 'revolute'", "free, ball, universal, hinge, slider, fixed"});
}

TEST(ModelFileErrors, UnknownKeyNamesItAndListsTheValidOnes) {
  ExpectModelError(
      Edit("offset: [0, 0, -0.42]", "ofset: [0, 0, -0.42]"), "ofset",
      {"unknown key 'ofset'", "did you mean 'offset'?", "valid keys: name, parent, joint, offset"});
}

TEST(ModelFileErrors, UnknownTopLevelKey) {
  ExpectModelError(Edit("angle_unit: deg", "angle_units: deg"), "angle_units",
                   {"unknown key 'angle_units' in the file", "did you mean 'angle_unit'?"});
}

TEST(ModelFileErrors, UnknownMarkerKey) {
  ExpectModelError(
      Edit("weight: 2.0", "wieght: 2.0"), "wieght",
      {"unknown key 'wieght' in marker 'LASI'", "valid keys: name, link, offset, weight"});
}

TEST(ModelFileErrors, UnknownCapsuleKey) {
  ExpectModelError(Edit("radius: 0.11", "radios: 0.11"), "radios", {"unknown key 'radios'"});
}

TEST(ModelFileErrors, KeyThatDoesNotFitTheJoint) {
  ExpectModelError(Edit("    orientation: [0, 0, 30]\n", "    axis: [1, 0, 0]\n"),
                   "axis: [1, 0, 0]",
                   {"key 'axis' does not apply to the ball joint of link 'hip_l'"});
}

TEST(ModelFileErrors, DuplicateKey) {
  ExpectModelError(
      Edit("    offset: [0, 0, -0.42]\n", "    offset: [0, 0, -0.42]\n    offset: [0, 0, 1]\n"),
      "offset: [0, 0, 1]", {"key 'offset' appears twice in link 'knee_l'"});
}

TEST(ModelFileErrors, WrongFormat) {
  ExpectModelError(Edit("format: mc.model", "format: mc.calibration"), "format: mc.calibration",
                   {"format is 'mc.calibration'", "'mc.model'"});
}

TEST(ModelFileErrors, MissingFormat) {
  const std::string text = Edit("format: mc.model\n", "");
  ExpectInputError([&] { ParseModelYaml(text, kFile); }, kFile, 1,
                   {"has no 'format'", "format: mc.model"});
}

TEST(ModelFileErrors, NewerFormatVersion) {
  ExpectModelError(Edit("format_version: 1", "format_version: 2.1"), "format_version",
                   {"format_version 2.1 is newer than this reader", "version 1.x"});
  ExpectModelError(Edit("format_version: 1", "format_version: 2"), "format_version",
                   {"format_version 2 is newer"});
}

TEST(ModelFileErrors, MalformedFormatVersion) {
  ExpectModelError(Edit("format_version: 1", "format_version: one"), "format_version",
                   {"format_version 'one' is not MAJOR.MINOR"});
}

TEST(ModelFileErrors, BadAngleUnit) {
  ExpectModelError(Edit("angle_unit: deg", "angle_unit: grad"), "grad",
                   {"angle_unit 'grad' is neither 'deg' nor 'rad'"});
}

TEST(ModelFileErrors, NaNAndInfinity) {
  ExpectModelError(Edit("offset: [0, 0, -0.42]", "offset: [0, .nan, -0.42]"), ".nan",
                   {"'offset' of link 'knee_l' item 2 is NaN"});
  ExpectModelError(Edit("offset: [0, 0, -0.42]", "offset: [0, .inf, -0.42]"), ".inf, -0.42",
                   {"is infinite"});
}

TEST(ModelFileErrors, NegativeRadiusAndWeight) {
  ExpectModelError(Edit("radius: 0.11", "radius: -0.11"), "radius: -0.11", {"is negative"});
  ExpectModelError(Edit("weight: 2.0", "weight: -2.0"), "weight: -2.0",
                   {"'weight' of marker 'LASI' is negative"});
}

TEST(ModelFileErrors, ParallelUniversalAxes) {
  ExpectModelError(Edit("axis2: [1, 0, 0]", "axis2: [0, -3, 0]"), "axis2",
                   {"axis2 of link 'wrist_l' is parallel to its axis"});
}

TEST(ModelFileErrors, YamlSyntaxErrorHasItsLine) {
  ExpectModelError(Edit("offset: [0, 0, -0.42]", "offset: [0, 0, -0.42]]"), "-0.42]]",
                   {"YAML syntax error"});
}

TEST(ModelFileErrors, EmptyFileAndWrongTopLevel) {
  ExpectInputError([] { ParseModelYaml("", kFile); }, kFile, 1, {"the file holds no data"});
  ExpectInputError([] { ParseModelYaml("- a\n- b\n", kFile); }, kFile, 1,
                   {"the file must be a mapping"});
  ExpectInputError([] { ParseModelYaml("a: 1\n---\nb: 2\n", kFile); }, kFile, 2,
                   {"more than one YAML document"});
  // A lone ',' makes yaml-cpp's LoadAll produce documents without end.
  ExpectInputError([] { ParseModelYaml(",", kFile); }, kFile, 1, {"the file holds no data"});
}

TEST(ModelFileErrors, NoLinks) {
  ExpectInputError(
      [] { ParseModelYaml("format: mc.model\nformat_version: 1\nlinks: []\n", kFile); }, kFile, 3,
      {"the model has no links"});
}

// No input crashes the reader: random damage to a valid file either still
// parses or raises InputError (ExpectNoCrash fails on any other exception).
TEST(ModelFileErrors, DamagedFilesNeverCrash) {
  std::mt19937 rng(12345);
  const std::string alphabet = "[]{}:,-#&*!|>'\"% \n\t0123456789.abcxyz";
  int parsed = 0, refused = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const std::string text = test::DamageText(kModel, alphabet, 4, rng);
    try {
      ParseModelYaml(text, kFile);
      ++parsed;
    } catch (const InputError& error) {
      ++refused;
      EXPECT_EQ(error.file(), kFile);
      EXPECT_EQ(error.place().rfind("line ", 0), 0u) << error.what();
    } catch (const std::exception& other) {
      ADD_FAILURE() << "not an InputError: " << other.what() << "\n" << text;
    }
  }
  EXPECT_GT(refused, 1000);
  EXPECT_GT(parsed, 10);
}

// --- Marker sets ---

const std::string kMarkerSet = R"(format: mc.markerset
format_version: 1
markers:
  - {name: RASI, link: pelvis, offset: [0.06, -0.12, 0.02]}
  - {name: RKNE, link: knee_l, offset: [0, -0.05, 0], weight: 0.5}
  - name: TOOL
    link: tool
    offset: [0.01, 0, 0]
)";

TEST(MarkerSetFile, ReplacesTheModelsMarkers) {
  Model m = ParseModelYaml(kModel, kFile);
  ParseMarkerSetYaml(kMarkerSet, "set.yaml", &m);
  ASSERT_EQ(m.num_markers(), 3);
  EXPECT_EQ(m.FindMarker("LASI"), -1);
  EXPECT_EQ(m.marker(0).name, "RASI");
  EXPECT_EQ(m.marker(1).link, m.FindLink("knee_l"));
  EXPECT_DOUBLE_EQ(m.marker(1).weight, 0.5);
  EXPECT_EQ(m.marker(2).link, m.FindLink("tool"));
  EXPECT_TRUE(m.marker(2).marker_in_link.isApprox(Eigen::Vector3d(0.01, 0, 0)));
}

TEST(MarkerSetFile, RoundTripAndFiles) {
  Model m = ParseModelYaml(kModel, kFile);
  ParseMarkerSetYaml(kMarkerSet, "set.yaml", &m);
  Model other = ParseModelYaml(kModel, kFile);
  ParseMarkerSetYaml(MarkerSetToYaml(m), "again.yaml", &other);
  ExpectSameModel(m, other, 1e-15);

  test::TempDir dir;
  WriteMarkerSetFile(dir.File("set.yaml"), m);
  Model third = ParseModelYaml(kModel, kFile);
  ReadMarkerSetFile(dir.File("set.yaml"), &third);
  ExpectSameModel(m, third, 1e-15);

  // An empty set is valid and clears the markers.
  Model none = ParseModelYaml(kModel, kFile);
  none.ClearMarkers();
  ParseMarkerSetYaml(MarkerSetToYaml(none), "empty.yaml", &third);
  EXPECT_EQ(third.num_markers(), 0);
}

TEST(MarkerSetFile, ErrorsLeaveTheModelUnchanged) {
  Model m = ParseModelYaml(kModel, kFile);
  std::string text = kMarkerSet;
  text.replace(text.find("link: tool"), 10, "link: tol");
  ExpectInputError([&] { ParseMarkerSetYaml(text, "set.yaml", &m); }, "set.yaml",
                   LineOf(text, "link: tol"), {"marker 'TOOL' is on unknown link 'tol'", "'tool'"});
  ASSERT_EQ(m.num_markers(), 2);
  EXPECT_EQ(m.marker(0).name, "LASI");
}

TEST(MarkerSetFile, HeaderAndKeyErrors) {
  Model m = ParseModelYaml(kModel, kFile);
  std::string wrong_format = kMarkerSet;
  wrong_format.replace(0, 20, "format: mc.model");
  ExpectInputError([&] { ParseMarkerSetYaml(wrong_format, "set.yaml", &m); }, "set.yaml", 1,
                   {"format is 'mc.model'", "'mc.markerset'"});
  std::string extra = kMarkerSet + "links: []\n";
  ExpectInputError([&] { ParseMarkerSetYaml(extra, "set.yaml", &m); }, "set.yaml",
                   LineOf(extra, "links"),
                   {"unknown key 'links'", "valid keys: format, format_version, markers"});
  std::string duplicate = kMarkerSet;
  duplicate.replace(duplicate.find("name: TOOL"), 10, "name: RASI");
  ExpectInputError([&] { ParseMarkerSetYaml(duplicate, "set.yaml", &m); }, "set.yaml",
                   LineOf(duplicate, "- name: RASI"), {"duplicate marker name 'RASI'"});
  std::string missing_link = kMarkerSet;
  missing_link.replace(missing_link.find("    link: tool\n"), 15, "");
  ExpectInputError([&] { ParseMarkerSetYaml(missing_link, "set.yaml", &m); }, "set.yaml",
                   LineOf(missing_link, "name: TOOL"), {"marker 'TOOL' has no 'link'"});
}

// FNV-1a, 64 bits: a fixture of a text without storing the text.
uint64_t Fingerprint(const std::string& text) {
  uint64_t hash = 14695981039346656037ull;
  for (const unsigned char c : text) hash = (hash ^ c) * 1099511628211ull;
  return hash;
}

// Every model and marker set in models/ reads to the same model as the
// reader of session 12 (yaml-cpp's node tree, before the event-built tree):
// the fingerprints of ModelToYaml / MarkerSetToYaml of what it read, which
// keep every double's bits (shortest round-trip form).
TEST(ModelFile, EveryShippedModelReadsAsBefore) {
  const std::pair<const char*, uint64_t> models[] = {
      {"human20.yaml", 16247405359014100891ull},
      {"human34.yaml", 12718371196130827015ull},
      {"human41.yaml", 9194608884445687484ull},
      {"human115.yaml", 10723178747228283454ull},
  };
  const std::pair<const char*, uint64_t> marker_sets[] = {
      {"human20.markers20.yaml", 8936208165606558651ull},
      {"human20.markers40.yaml", 16191819274536013983ull},
      {"human34.markers20.yaml", 8936208165606558651ull},
      {"human34.markers40.yaml", 16191819274536013983ull},
      {"human41.markers20.yaml", 8936208165606558651ull},
      {"human41.markers40.yaml", 16191819274536013983ull},
      {"human41.plugin_gait.yaml", 17698745193142714879ull},
      {"human115.markers20.yaml", 2081197318986511958ull},
      {"human115.markers40.yaml", 4967749113342681035ull},
  };
  for (const auto& [name, expected] : models) {
    const Model model = ReadModelFile(test::Models(name));
    EXPECT_EQ(Fingerprint(ModelToYaml(model)), expected) << name;
  }
  for (const auto& [name, expected] : marker_sets) {
    const std::string file = name;
    Model model = ReadModelFile(test::Models(file.substr(0, file.find('.')) + ".yaml"));
    ReadMarkerSetFile(test::Models(name), &model);
    EXPECT_EQ(Fingerprint(MarkerSetToYaml(model)), expected) << name;
  }
}

}  // namespace
}  // namespace mc
