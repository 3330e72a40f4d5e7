// Tests of the example subject models, marker sets and camera rigs in models/
// (written by models/generate.py): they load with the stated sizes, the
// subjects are realistic and their documented sign conventions hold, markers
// are well spread and observe every DOF they should, and every camera of the
// rigs sees the whole capture volume.

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"
#include "formats/calibration/calibration_file.h"
#include "formats/subject/bvh.h"
#include "formats/subject/model_file.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string ModelsPath(const std::string& name) {
  return (test::SourceDir() / "models" / name).string();
}

std::string HumanName(int dof) { return "human" + std::to_string(dof); }

Model ReadHuman(int dof) { return ReadModelFile(ModelsPath(HumanName(dof) + ".yaml")); }

std::vector<std::string> kSharedLinks = {
    "pelvis",     "spine",      "chest",   "neck",    "head",    "clavicle_l", "clavicle_r",
    "shoulder_l", "shoulder_r", "elbow_l", "elbow_r", "wrist_l", "wrist_r",    "hip_l",
    "hip_r",      "knee_l",     "knee_r",  "ankle_l", "ankle_r", "toes_l",     "toes_r"};

bool IsFingerLink(const std::string& name) {
  for (const char* finger : {"thumb", "index", "middle", "ring", "little"}) {
    if (name.rfind(finger, 0) == 0) return true;
  }
  return false;
}

// A generic pose: every rotational coordinate moved off its default by a
// different amount (up to ~0.3 rad), kept inside the limits; the root a little
// displaced and turned.
Eigen::VectorXd GenericPose(const Model& model) {
  Eigen::VectorXd q = model.DefaultPose();
  for (int i = 0; i < model.num_dof(); ++i) {
    const Dof& dof = model.dof(i);
    double step = dof.rotational ? 0.3 * std::sin(1.7 * i + 0.4) : 0.1 * std::cos(2.3 * i);
    double lower = std::max(dof.lower, -1e3), upper = std::min(dof.upper, 1e3);
    double value = q[i] + step;
    if (value < lower || value > upper) value = q[i] - step;
    q[i] = std::clamp(value, lower, upper);
  }
  return q;
}

// The stacked marker Jacobian (3 rows per marker) at pose q.
Eigen::MatrixXd StackedMarkerJacobian(const Model& model, const Eigen::VectorXd& q) {
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  Eigen::MatrixXd stacked(3 * model.num_markers(), model.num_dof());
  Jacobian3X jacobian(3, model.num_dof());
  for (int m = 0; m < model.num_markers(); ++m) {
    MarkerJacobian(model, data, m, jacobian);
    stacked.middleRows(3 * m, 3) = jacobian;
  }
  return stacked;
}

// Numerical rank with a relative threshold far below the smallest genuine
// singular value of these models (~1e-4 of the largest) and far above
// rounding (~1e-16).
int NumericalRank(const Eigen::MatrixXd& matrix, Eigen::VectorXd* singular_values = nullptr) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(matrix);
  const Eigen::VectorXd& s = svd.singularValues();
  if (singular_values) *singular_values = s;
  int rank = 0;
  for (int i = 0; i < s.size(); ++i) rank += s[i] > 1e-9 * s[0] ? 1 : 0;
  return rank;
}

double MinMarkerDistance(const Model& model, const Eigen::VectorXd& q, std::string* pair) {
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  double best = std::numeric_limits<double>::infinity();
  for (int a = 0; a < model.num_markers(); ++a) {
    for (int b = a + 1; b < model.num_markers(); ++b) {
      double d = (data.marker_in_world[a] - data.marker_in_world[b]).norm();
      if (d < best) {
        best = d;
        *pair = model.marker(a).name + " and " + model.marker(b).name;
      }
    }
  }
  return best;
}

double DistanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b) {
  Eigen::Vector3d ab = b - a;
  double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// ---------------------------------------------------------------------------
// Subject models.

class HumanModelTest : public ::testing::TestWithParam<int> {};

TEST_P(HumanModelTest, LoadsWithStatedDofAnd40Markers) {
  const int dof = GetParam();
  Model model = ReadHuman(dof);
  EXPECT_EQ(model.name, HumanName(dof));
  EXPECT_EQ(model.num_dof(), dof);
  EXPECT_EQ(model.num_markers(), 40);
  for (const std::string& name : kSharedLinks) {
    EXPECT_GE(model.FindLink(name), 0) << HumanName(dof) << " lacks the shared link " << name;
  }
  EXPECT_EQ(model.link(0).name, "pelvis");
  EXPECT_EQ(model.link(0).joint.type, JointType::kFree);
}

TEST_P(HumanModelTest, DefaultPoseIsARealisticStandingAdult) {
  const int dof = GetParam();
  Model model = ReadHuman(dof);
  Eigen::VectorXd q = model.DefaultPose();
  for (int i = 0; i < model.num_dof(); ++i) {
    EXPECT_GE(q[i], model.dof(i).lower) << model.dof(i).name;
    EXPECT_LE(q[i], model.dof(i).upper) << model.dof(i).name;
  }
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  EXPECT_NEAR(data.link_origin_in_world[model.FindLink("pelvis")].z(), 0.95, 1e-9);
  // The body's extent from the capsules: stature ~1.75 m, standing on z = 0,
  // and every link with a capsule of a realistic radius (1 cm .. 13 cm, fingers
  // from 7 mm).
  double top = -1e9, bottom = 1e9;
  for (int l = 0; l < model.num_links(); ++l) {
    const Capsule& capsule = model.link(l).capsule;
    ASSERT_GT(capsule.radius, 0) << model.link(l).name << " has no capsule";
    EXPECT_LE(capsule.radius, 0.13) << model.link(l).name;
    EXPECT_GE(capsule.radius, IsFingerLink(model.link(l).name) ? 0.007 : 0.01)
        << model.link(l).name;
    for (const Eigen::Vector3d& end : {capsule.start, capsule.end}) {
      Eigen::Vector3d p = data.world_from_link_rotation[l] * end + data.link_origin_in_world[l];
      top = std::max(top, p.z() + capsule.radius);
      bottom = std::min(bottom, p.z() - capsule.radius);
    }
  }
  EXPECT_NEAR(top - bottom, 1.75, 0.03);
  EXPECT_NEAR(bottom, 0.0, 0.005);
}

// The sign conventions the YAML headers document.
TEST_P(HumanModelTest, SignConventionsHoldOnBothSides) {
  const int dof = GetParam();
  Model model = ReadHuman(dof);
  KinematicsData rest(model);
  ForwardKinematics(model, model.DefaultPose(), &rest);
  auto moved = [&](const std::string& coordinate, double angle, const std::string& link) {
    Eigen::VectorXd q = model.DefaultPose();
    int index = -1;
    for (int i = 0; i < model.num_dof(); ++i) {
      if (model.dof(i).name == coordinate) index = i;
    }
    EXPECT_GE(index, 0) << coordinate;
    if (index >= 0) q[index] += angle;
    KinematicsData data(model);
    ForwardKinematics(model, q, &data);
    int l = model.FindLink(link);
    return Eigen::Vector3d(data.link_origin_in_world[l] - rest.link_origin_in_world[l]);
  };
  const char* knee_coordinate = dof == 115 ? ".a1" : ".angle";
  for (const char* side : {"_l", "_r"}) {
    std::string s = side;
    // Knee flexion swings the ankle back and up.
    Eigen::Vector3d ankle = moved("knee" + s + knee_coordinate, 0.5, "ankle" + s);
    EXPECT_LT(ankle.x(), -0.1) << s;
    EXPECT_GT(ankle.z(), 0.02) << s;
    // Elbow flexion swings the wrist forward and up.
    Eigen::Vector3d wrist = moved("elbow" + s + ".angle", 0.5, "wrist" + s);
    EXPECT_GT(wrist.x(), 0.1) << s;
    EXPECT_GT(wrist.z(), 0.02) << s;
    // Hip flexion (negative ry) swings the knee forward.
    EXPECT_GT(moved("hip" + s + ".ry", -0.5, "knee" + s).x(), 0.1) << s;
    // Hip rx > 0 swings the knee toward +y: out on the left, in on the right.
    EXPECT_GT(moved("hip" + s + ".rx", 0.3, "knee" + s).y(), 0.05) << s;
    if (dof != 20) {
      // Ankle dorsiflexion raises the toes.
      std::string ankle_coordinate = "ankle" + s + (dof == 115 ? ".a1" : ".angle");
      EXPECT_GT(moved(ankle_coordinate, 0.3, "toes" + s).z(), 0.02) << s;
    } else {
      // Shoulder flexion (a1) swings the elbow forward, abduction (a2) out.
      EXPECT_GT(moved("shoulder" + s + ".a1", 0.5, "elbow" + s).x(), 0.1) << s;
      double out = s == "_l" ? 1.0 : -1.0;
      EXPECT_GT(out * moved("shoulder" + s + ".a2", 0.5, "elbow" + s).y(), 0.1) << s;
    }
  }
}

TEST_P(HumanModelTest, MarkerSetsLoadOntoTheModel) {
  const int dof = GetParam();
  Model model = ReadHuman(dof);
  Model with40 = model;
  ReadMarkerSetFile(ModelsPath(HumanName(dof) + ".markers40.yaml"), &with40);
  ASSERT_EQ(with40.num_markers(), 40);
  // The model's own markers are the 40-marker set.
  for (int m = 0; m < 40; ++m) {
    EXPECT_EQ(with40.marker(m).name, model.marker(m).name);
    EXPECT_EQ(with40.marker(m).link, model.marker(m).link);
    EXPECT_LT((with40.marker(m).marker_in_link - model.marker(m).marker_in_link).norm(), 1e-12);
  }
  Model with20 = model;
  ReadMarkerSetFile(ModelsPath(HumanName(dof) + ".markers20.yaml"), &with20);
  ASSERT_EQ(with20.num_markers(), 20);
  // The 20 are a subset of the 40, at the same places.
  for (int m = 0; m < 20; ++m) {
    int in40 = model.FindMarker(with20.marker(m).name);
    ASSERT_GE(in40, 0) << with20.marker(m).name;
    EXPECT_EQ(model.marker(in40).link, with20.marker(m).link);
    EXPECT_LT((model.marker(in40).marker_in_link - with20.marker(m).marker_in_link).norm(), 1e-12);
  }
}

TEST_P(HumanModelTest, MarkersAreSpreadAndOnTheSkin) {
  const int dof = GetParam();
  Model model = ReadHuman(dof);
  Eigen::VectorXd q = model.DefaultPose();
  std::string pair;
  EXPECT_GE(MinMarkerDistance(model, q, &pair), 0.03) << pair;
  // Outside every capsule (so that occlusion never hides a marker for good)
  // and at most 4 cm off the nearest capsule surface.
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  for (int m = 0; m < model.num_markers(); ++m) {
    const Eigen::Vector3d& p = data.marker_in_world[m];
    double nearest = std::numeric_limits<double>::infinity();
    for (int l = 0; l < model.num_links(); ++l) {
      const Capsule& c = model.link(l).capsule;
      if (c.radius <= 0) continue;
      Eigen::Vector3d a = data.world_from_link_rotation[l] * c.start + data.link_origin_in_world[l];
      Eigen::Vector3d b = data.world_from_link_rotation[l] * c.end + data.link_origin_in_world[l];
      nearest = std::min(nearest, DistanceToSegment(p, a, b) - c.radius);
    }
    EXPECT_GT(nearest, 0.004) << model.marker(m).name << " is inside or on a capsule";
    EXPECT_LT(nearest, 0.04) << model.marker(m).name << " floats off the body";
  }
}

INSTANTIATE_TEST_SUITE_P(AllHumans, HumanModelTest, ::testing::Values(20, 34, 41, 115),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return HumanName(info.param);
                         });

// Every DOF of the 20-, 34- and 41-DOF models is observable from the 40
// markers, and from the 20-marker subset too: the stacked marker Jacobian at
// a generic pose has full column rank.
TEST(HumanObservability, SmallModelsHaveFullRankWith40And20Markers) {
  for (int dof : {20, 34, 41}) {
    for (int count : {40, 20}) {
      Model model = ReadHuman(dof);
      ReadMarkerSetFile(ModelsPath(HumanName(dof) + ".markers" + std::to_string(count) + ".yaml"),
                        &model);
      Eigen::VectorXd s;
      int rank = NumericalRank(StackedMarkerJacobian(model, GenericPose(model)), &s);
      EXPECT_EQ(rank, dof) << HumanName(dof) << " with " << count << " markers";
      // Conditioning: with 40 markers the weakest direction (a wrist or
      // humeral twist) is ~0.6 % of the strongest; with 20, human41's weakest
      // (chest lateral bend traded against clavicle elevation and the neck:
      // the 20-marker set has no marker on the chest itself) is ~0.03 %.
      EXPECT_GT(s[s.size() - 1], (count == 40 ? 1e-3 : 1e-4) * s[0])
          << HumanName(dof) << " with " << count << " markers: a DOF is barely observable";
    }
  }
}

// human115 with the 40 markers: the 46 finger DOF carry no marker (their
// Jacobian columns are exactly zero), and of the 69 others 10 are not
// observable either, all of them by construction of a marker set made for the
// 41-DOF skeleton:
//   - toes_l, toes_r (2): no marker on the toes (TOE sits on the metatarsal
//     head, i.e. the foot);
//   - the lumbar chain spine, spine1, spine2 (9 DOF, markers only on spine2:
//     T10, STRN) shows only through spine2's and its children's poses: 3
//     combinations of the three are invisible;
//   - the neck chain neck, neck1, head (9 DOF, markers only on the head) shows
//     only as the head's 6-DOF pose: 3 invisible;
//   - each shoulder girdle, clavicle (3) + scapula (3) with SHO on the
//     scapula: the turn of the pair about the line from the sternoclavicular
//     joint to the glenohumeral centre that keeps SHO in place (1 per side).
// So the rank is 115 - 46 - 10 = 59; IK must hold those DOF with its prior.
TEST(HumanObservability, Human115ObservesAllButFingersToesAndChainTwists) {
  Model model = ReadHuman(115);
  Eigen::MatrixXd jacobian = StackedMarkerJacobian(model, GenericPose(model));
  std::vector<int> finger, non_finger;
  for (int i = 0; i < model.num_dof(); ++i) {
    (IsFingerLink(model.link(model.dof(i).link).name) ? finger : non_finger).push_back(i);
  }
  EXPECT_EQ(finger.size(), 46u);
  EXPECT_EQ(non_finger.size(), 69u);
  for (int i : finger) EXPECT_EQ(jacobian.col(i).norm(), 0.0) << model.dof(i).name;

  auto rank_without = [&](const std::vector<std::string>& prefixes) {
    Eigen::MatrixXd kept(jacobian.rows(), 0);
    for (int i = 0; i < model.num_dof(); ++i) {
      const std::string& link = model.link(model.dof(i).link).name;
      bool drop = false;
      for (const std::string& prefix : prefixes) drop = drop || link == prefix;
      if (!drop) {
        kept.conservativeResize(Eigen::NoChange, kept.cols() + 1);
        kept.col(kept.cols() - 1) = jacobian.col(i);
      }
    }
    return NumericalRank(kept);
  };
  const int rank = NumericalRank(jacobian);
  EXPECT_EQ(rank, 59);
  // Each group's share of the rank: its DOF minus its unobservable ones.
  EXPECT_EQ(rank - rank_without({"toes_l", "toes_r"}), 0);
  EXPECT_EQ(rank - rank_without({"spine", "spine1", "spine2"}), 9 - 3);
  EXPECT_EQ(rank - rank_without({"neck", "neck1", "head"}), 9 - 3);
  EXPECT_EQ(rank - rank_without({"clavicle_l", "scapula_l"}), 6 - 1);
  EXPECT_EQ(rank - rank_without({"clavicle_r", "scapula_r"}), 6 - 1);
  // Everything else of the 69 (pelvis, chest, arms, forearm twist, wrists,
  // legs with the knee's axial rotation and both ankle axes) is observable.
  EXPECT_EQ(rank - rank_without({"spine", "spine1", "spine2", "neck", "neck1", "head", "clavicle_l",
                                 "scapula_l", "clavicle_r", "scapula_r", "toes_l", "toes_r"}),
            6 + 6 + 5 + 5);
}

// ---------------------------------------------------------------------------
// Camera rigs.

struct RigCase {
  const char* file;
  int cameras;
  double frame_rate_hz;
  int width, height;
  Eigen::Vector3d volume_min, volume_max;
};

class RigTest : public ::testing::TestWithParam<RigCase> {};

TEST_P(RigTest, EveryCameraSeesTheWholeVolumeFromOutside) {
  const RigCase& rig = GetParam();
  Calibration calibration = ReadCalibrationFile(ModelsPath(rig.file));
  ASSERT_EQ(static_cast<int>(calibration.cameras.size()), rig.cameras);
  EXPECT_EQ(calibration.up_axis, "z");
  EXPECT_EQ(calibration.frame_rate_hz, rig.frame_rate_hz);
  ASSERT_TRUE(calibration.has_capture_volume);
  EXPECT_LT((calibration.volume_min - rig.volume_min).norm(), 1e-12);
  EXPECT_LT((calibration.volume_max - rig.volume_max).norm(), 1e-12);
  const Eigen::Vector3d& lo = calibration.volume_min;
  const Eigen::Vector3d& hi = calibration.volume_max;
  std::set<std::string> ids, serials;
  for (const Camera& camera : calibration.cameras) {
    SCOPED_TRACE(camera.id);
    ids.insert(camera.id);
    serials.insert(camera.serial);
    EXPECT_EQ(camera.width, rig.width);
    EXPECT_EQ(camera.height, rig.height);
    // Mild barrel distortion, a principal point a little off centre.
    EXPECT_LT(camera.intrinsics.k1, -0.04);
    EXPECT_GT(camera.intrinsics.k1, -0.11);
    EXPECT_LT(std::abs(camera.intrinsics.cx - (rig.width - 1) / 2.0), 10.0);
    EXPECT_LT(std::abs(camera.intrinsics.cy - (rig.height - 1) / 2.0), 10.0);
    Eigen::Vector3d c = camera.CenterInWorld();
    EXPECT_FALSE((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all())
        << "the camera sits inside the capture volume";
    // No roll: the camera's x axis is horizontal, its y axis points down.
    Eigen::Matrix3d r = camera.world_from_camera.RotationMatrix();
    EXPECT_NEAR(r.col(0).z(), 0.0, 1e-12);
    EXPECT_LT(r.col(1).z(), 0.0);
    for (int corner = 0; corner < 8; ++corner) {
      Eigen::Vector3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                        (corner & 4) ? hi.z() : lo.z());
      Eigen::Vector2d pixel;
      ASSERT_TRUE(ProjectToPixel(camera, p, &pixel)) << "corner " << p.transpose() << " is behind";
      EXPECT_TRUE(camera.InImage(pixel))
          << "corner " << p.transpose() << " projects to " << pixel.transpose();
    }
    // Aimed at the volume: its centre projects near the image centre.
    Eigen::Vector2d centre_pixel;
    ASSERT_TRUE(ProjectToPixel(camera, 0.5 * (lo + hi), &centre_pixel));
    EXPECT_LT((centre_pixel - Eigen::Vector2d(rig.width / 2.0, rig.height / 2.0)).norm(),
              0.1 * rig.width);
  }
  EXPECT_EQ(static_cast<int>(ids.size()), rig.cameras);
  EXPECT_EQ(static_cast<int>(serials.size()), rig.cameras);
  EXPECT_EQ(calibration.cameras.front().id, "cam01");
}

INSTANTIATE_TEST_SUITE_P(
    BothRigs, RigTest,
    ::testing::Values(RigCase{"studio10.yaml", 10, 30, 1024, 1024, {-1.5, -1.5, 0}, {1.5, 1.5, 2}},
                      RigCase{"studio16.yaml", 16, 120, 2048, 1088, {-2, -2, 0}, {2, 2, 2.2}}),
    [](const ::testing::TestParamInfo<RigCase>& info) {
      return std::string(info.param.file).substr(0, 8);
    });

// ---------------------------------------------------------------------------
// Marker sets for the CMU BVH skeleton.

TEST(CmuBvhMarkers, LoadOntoTheBvhSkeletonAndSitOnAStandingBody) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_01.bvh");
  BvhFile bvh = ReadBvhFile(shared_path.string());
  BvhImportOptions options;
  options.meters_per_unit = 0.056;  // the unit the marker sets assume
  Model skeleton = ModelFromBvh(bvh, options);
  Eigen::MatrixXd poses = PoseFromBvhMotion(bvh, skeleton, options.meters_per_unit);
  ASSERT_GT(poses.rows(), 0);
  for (int count : {40, 20}) {
    SCOPED_TRACE(count);
    Model model = skeleton;
    ReadMarkerSetFile(ModelsPath("cmu_bvh.markers" + std::to_string(count) + ".yaml"), &model);
    ASSERT_EQ(model.num_markers(), count);
    Eigen::VectorXd rest = Eigen::VectorXd::Zero(model.num_dof());
    std::string pair;
    EXPECT_GE(MinMarkerDistance(model, rest, &pair), 0.03) << "at rest: " << pair;
    // Outside the capsules ModelFromBvh gives the skeleton, so that a
    // renderer's occlusion test never hides a marker for good.
    {
      KinematicsData data(model);
      ForwardKinematics(model, rest, &data);
      for (int m = 0; m < model.num_markers(); ++m) {
        for (int l = 0; l < model.num_links(); ++l) {
          const Capsule& c = model.link(l).capsule;
          if (c.radius <= 0) continue;
          Eigen::Vector3d a =
              data.world_from_link_rotation[l] * c.start + data.link_origin_in_world[l];
          Eigen::Vector3d b =
              data.world_from_link_rotation[l] * c.end + data.link_origin_in_world[l];
          EXPECT_GT(DistanceToSegment(data.marker_in_world[m], a, b) - c.radius, 0.003)
              << model.marker(m).name << " is inside the capsule of " << model.link(l).name;
        }
      }
    }
    // In the first frame of the real motion (the subject stands), the
    // markers must sit where a standing body has them: this checks the axes
    // and unit the offsets assume.
    Eigen::VectorXd q = poses.row(0).transpose();
    EXPECT_GE(MinMarkerDistance(model, q, &pair), 0.02) << "frame 0: " << pair;
    KinematicsData data(model);
    ForwardKinematics(model, q, &data);
    auto at = [&](const std::string& name) {
      int m = model.FindMarker(name);
      EXPECT_GE(m, 0) << name;
      return m >= 0 ? data.marker_in_world[m] : Eigen::Vector3d(Eigen::Vector3d::Constant(NAN));
    };
    // The pelvis (Hips) frame keeps the BVH axes: +X the subject's left, +Y
    // up, +Z forward.
    int hips = model.FindLink("Hips");
    ASSERT_GE(hips, 0);
    Eigen::Vector3d left = data.world_from_link_rotation[hips] * Eigen::Vector3d::UnitX();
    Eigen::Vector3d forward = data.world_from_link_rotation[hips] * Eigen::Vector3d::UnitZ();
    Eigen::Vector3d pelvis = 0.5 * (at("LFWT") + at("RFWT"));
    Eigen::Vector3d ankles = 0.5 * (at("LANK") + at("RANK"));
    EXPECT_GT(at("LFHD").z(), pelvis.z() + 0.4);
    EXPECT_GT(pelvis.z(), ankles.z() + 0.5);
    EXPECT_GT((at("LFWT") - at("RFWT")).dot(left), 0.15);
    EXPECT_GT((at("LKNE") - at("RKNE")).dot(left), 0.15);
    EXPECT_GT((at("LSHO") - at("RSHO")).dot(left), 0.25);
    EXPECT_GT((at("LFIN") - at("RFIN")).dot(left), 0.2);
    // Toes ahead of the ankles, the front of the pelvis ahead of the back.
    EXPECT_GT((at("LTOE") - at("LANK")).dot(forward), 0.08);
    EXPECT_GT((at("RTOE") - at("RANK")).dot(forward), 0.08);
    if (count == 40) {
      EXPECT_GT((at("LFWT") - at("LBWT")).dot(forward), 0.1);
      EXPECT_GT((at("CLAV") - at("C7")).dot(forward), 0.1);
      EXPECT_GT((at("LFHD") - at("LBHD")).dot(forward), 0.1);
      EXPECT_GT((at("LTOE") - at("LHEE")).dot(forward), 0.1);
    }
  }
}

// ---------------------------------------------------------------------------
// The committed files are what models/generate.py writes.

TEST(ModelsGenerator, CommittedFilesAreCurrent) {
  if (!std::filesystem::exists("/usr/bin/python3")) {
    GTEST_SKIP() << "/usr/bin/python3 is absent: cannot rerun models/generate.py";
  }
  test::CommandResult result =
      test::RunCommand("/usr/bin/python3 " + ModelsPath("generate.py") + " --check");
  EXPECT_EQ(result.exit_code, 0) << result.err;
}

}  // namespace
}  // namespace mc
