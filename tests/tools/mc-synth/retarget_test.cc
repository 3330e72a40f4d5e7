// Retargeting BVH motion onto the project's models (tools/mc-synth/retarget.h):
// a skeleton mapped onto itself moves exactly as recorded; a hinge takes the
// rotation's twist about its axis; CMU 131_02 on human41 keeps the joint
// limits and the feet on the floor and its markers move like the BVH
// skeleton's (same CMU marker names on both); bad maps are refused with the
// file and line.

#include "tools/mc-synth/retarget.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/kinematics/kinematics.h"
#include "core/util/error.h"
#include "formats/subject/bvh.h"
#include "formats/subject/model_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tools/mc-synth/motion.h"

namespace mc {
namespace {

using test::Models;

struct Clip {
  Model model;
  Eigen::MatrixXd motion;  // 30 Hz
};

Clip LoadClip(const std::string& path, double seconds) {
  const BvhFile bvh = ReadBvhFile(path);
  BvhImportOptions import;
  import.meters_per_unit = 0.056;
  import.world_up = "z";
  Clip clip;
  clip.model = ModelFromBvh(bvh, import);
  ReadMarkerSetFile(Models("cmu_bvh.markers40.yaml"), &clip.model);
  clip.motion = ResampleMotion(clip.model, PoseFromBvhMotion(bvh, clip.model, 0.056),
                               1.0 / bvh.frame_time_s, 30);
  clip.motion.conservativeResize(static_cast<int>(seconds * 30), Eigen::NoChange);
  return clip;
}

// Marker positions, frames x markers.
std::vector<std::vector<Eigen::Vector3d>> MarkerPaths(const Model& model,
                                                      const Eigen::MatrixXd& motion) {
  KinematicsData data(model);
  std::vector<std::vector<Eigen::Vector3d>> paths;
  for (int f = 0; f < motion.rows(); ++f) {
    ForwardKinematics(model, motion.row(f).transpose(), &data);
    paths.push_back(data.marker_in_world);
  }
  return paths;
}

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const int n = static_cast<int>(a.size());
  double ma = 0, mb = 0;
  for (int i = 0; i < n; ++i) ma += a[i] / n, mb += b[i] / n;
  double ab = 0, aa = 0, bb = 0;
  for (int i = 0; i < n; ++i) {
    ab += (a[i] - ma) * (b[i] - mb);
    aa += (a[i] - ma) * (a[i] - ma);
    bb += (b[i] - mb) * (b[i] - mb);
  }
  return ab / std::sqrt(aa * bb);
}

std::string WriteMap(const test::TempDir& dir, const Model& model) {
  std::string text =
      "format: mc.retarget\nformat_version: 1\nleft_hip: LeftHip\nright_hip: RightHip\n"
      "foot: LeftAnkle\nlinks:\n";
  for (const Link& link : model.links()) {
    text += "  - {link: " + link.name + ", source: " + link.name + "}\n";
  }
  test::WriteTextFile(dir.File("self.retarget.yaml"), text);
  return dir.File("self.retarget.yaml");
}

TEST(Retarget, ASkeletonMappedOntoItselfMovesAsRecorded) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_02.bvh");
  const Clip clip = LoadClip(shared_path.string(), 2);
  test::TempDir dir;
  RetargetSummary summary;
  const Eigen::MatrixXd motion = RetargetMotion(
      clip.model, clip.motion, clip.model, ReadRetargetFile(WriteMap(dir, clip.model)), &summary);
  EXPECT_EQ(summary.mapped_links, clip.model.num_links());
  EXPECT_NEAR(summary.scale, 1, 1e-12);
  const auto want = MarkerPaths(clip.model, clip.motion);
  const auto got = MarkerPaths(clip.model, motion);
  double worst = 0;
  for (size_t f = 0; f < want.size(); ++f) {
    for (size_t m = 0; m < want[f].size(); ++m)
      worst = std::max(worst, (got[f][m] - want[f][m]).norm());
  }
  EXPECT_LT(worst, 1e-9) << "m";
}

TEST(Retarget, AHingeTakesTheTwistAboutItsAxis) {
  // Source: root + ball "arm"; target: root + hinge about y, same lengths.
  Model source, target;
  for (Model* model : {&source, &target}) {
    Link root;
    root.name = "root";
    root.joint.type = JointType::kFree;
    model->AddLink(root);
    Link arm;
    arm.name = "arm";
    arm.parent = 0;
    arm.parent_from_joint.translation = Eigen::Vector3d(0, 0.2, 1);
    arm.joint.type = model == &source ? JointType::kBall : JointType::kHinge;
    arm.joint.axis = Eigen::Vector3d::UnitY();
    model->AddLink(arm);
    Link foot;  // below the root, for the scale
    foot.name = "foot";
    foot.parent = 0;
    foot.parent_from_joint.translation = Eigen::Vector3d(0, -0.2, -0.9);
    foot.joint.type = JointType::kFixed;
    model->AddLink(foot);
    Link other = foot;
    other.name = "other";
    other.parent_from_joint.translation = Eigen::Vector3d(0, 0.2, -0.9);
    model->AddLink(other);
  }
  test::TempDir dir;
  test::WriteTextFile(dir.File("m.yaml"),
                      "format: mc.retarget\nformat_version: 1\nleft_hip: other\nright_hip: foot\n"
                      "foot: foot\nlinks:\n  - {link: root, source: root}\n"
                      "  - {link: arm, source: arm}\n  - {link: other, source: other}\n"
                      "  - {link: foot, source: foot}\n");
  Eigen::MatrixXd motion = Eigen::MatrixXd::Zero(3, source.num_dof());
  const Eigen::Vector3d swing(0.3, 0, 0);
  motion.row(0).tail<3>() = Eigen::Vector3d(0, 0.5, 0);  // about the hinge only
  motion.row(1).tail<3>() = Eigen::Vector3d(0, -1.2, 0);
  motion.row(2).tail<3>() =  // 0.7 about y after a swing about x: the twist is 0.7
      LogSO3(ExpSO3(swing) * ExpSO3(Eigen::Vector3d(0, 0.7, 0)) * ExpSO3(-swing) * ExpSO3(swing));
  const Eigen::MatrixXd out =
      RetargetMotion(source, motion, target, ReadRetargetFile(dir.File("m.yaml")));
  const int hinge = target.link(1).first_dof;
  EXPECT_NEAR(out(0, hinge), 0.5, 1e-12);
  EXPECT_NEAR(out(1, hinge), -1.2, 1e-12);
  const Eigen::Quaterniond q(ExpSO3(motion.row(2).tail<3>().transpose()));
  EXPECT_NEAR(out(2, hinge), 2 * std::atan2(q.y(), q.w()), 1e-12);
}

TEST(Retarget, Cmu13102OnHuman41KeepsLimitsFeetOnTheFloorAndMovesLikeTheBvh) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_02.bvh");
  const Clip clip = LoadClip(shared_path.string(), 5);
  Model human = ReadModelFile(Models("human41.yaml"));
  RetargetSummary summary;
  const Eigen::MatrixXd motion =
      RetargetMotion(clip.model, clip.motion, human,
                     ReadRetargetFile(Models("cmu_bvh_to_human41.retarget.yaml")), &summary);
  EXPECT_EQ(summary.mapped_links, 18);
  EXPECT_GT(summary.scale, 0.9);
  EXPECT_LT(summary.scale, 1.2) << "human41's hips are about as high as CMU's at 0.056 m per unit";
  ASSERT_EQ(motion.rows(), clip.motion.rows());
  const Eigen::VectorXd lower = human.LowerLimits(), upper = human.UpperLimits();
  for (int f = 0; f < motion.rows(); ++f) {
    for (int d = 0; d < human.num_dof(); ++d) {
      ASSERT_TRUE(std::isfinite(motion(f, d)));
      ASSERT_GE(motion(f, d), lower[d]) << human.dof(d).name << " frame " << f;
      ASSERT_LE(motion(f, d), upper[d]) << human.dof(d).name << " frame " << f;
    }
  }
  const auto a = MarkerPaths(human, motion), b = MarkerPaths(clip.model, clip.motion);
  // Feet: with the lowest marker of the clip on the floor, a foot marker is
  // within 15 cm of it in every frame (measured 12 cm at most: a walk).
  double lowest = 1e9;
  for (const auto& frame : a) {
    for (const auto& x : frame) lowest = std::min(lowest, x.z());
  }
  const std::vector<std::string> feet = {"LHEE", "RHEE", "LTOE", "RTOE", "LANK", "RANK"};
  double highest_foot = 0;
  for (const auto& frame : a) {
    double foot = 1e9;
    for (const std::string& name : feet) foot = std::min(foot, frame[human.FindMarker(name)].z());
    highest_foot = std::max(highest_foot, foot - lowest);
  }
  std::fprintf(stderr, "lowest foot marker, highest over the frames: %.3f m\n", highest_foot);
  EXPECT_LT(highest_foot, 0.15);
  // The same markers relative to the pelvis markers' centre, turned about z by
  // the best fit, correlate with the BVH skeleton's path by path and axis.
  auto relative = [](const Model& model, const std::vector<std::vector<Eigen::Vector3d>>& paths,
                     const std::string& name) {
    std::vector<Eigen::Vector3d> out;
    for (const auto& frame : paths) {
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const char* p : {"LFWT", "RFWT", "LBWT", "RBWT"})
        centre += frame[model.FindMarker(p)] / 4;
      out.push_back(frame[model.FindMarker(name)] - centre);
    }
    return out;
  };
  const std::vector<std::string> tracked = {"LANK", "RANK", "LKNE", "RKNE", "LTOE", "RTOE",
                                            "LWRA", "RWRA", "LFIN", "RFIN", "LFHD", "RSHO"};
  Eigen::Matrix2d cross = Eigen::Matrix2d::Zero();
  for (const std::string& name : tracked) {
    const auto ra = relative(human, a, name), rb = relative(clip.model, b, name);
    for (size_t f = 0; f < ra.size(); ++f) cross += rb[f].head<2>() * ra[f].head<2>().transpose();
  }
  const double angle = std::atan2(cross(0, 1) - cross(1, 0), cross(0, 0) + cross(1, 1));
  const Eigen::Matrix2d turn = Eigen::Rotation2Dd(angle).toRotationMatrix();
  for (const std::string& name : tracked) {
    const auto ra = relative(human, a, name), rb = relative(clip.model, b, name);
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> xa, xb;
      for (size_t f = 0; f < ra.size(); ++f) {
        Eigen::Vector3d turned = rb[f];
        turned.head<2>() = turn * rb[f].head<2>();
        xa.push_back(ra[f][axis]);
        xb.push_back(turned[axis]);
      }
      const double r = Correlation(xa, xb);
      std::fprintf(stderr, "%s axis %d: correlation %.3f\n", name.c_str(), axis, r);
      // The head sways sideways by a few cm only (human41's head is fixed to
      // its neck, CMU's turns on two joints): measured 0.68 there.
      EXPECT_GT(r, name == "LFHD" && axis == 1 ? 0.6 : 0.8) << name << " axis " << axis;
    }
  }
}

TEST(Retarget, BadMapsNameTheFileAndLine) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_02.bvh");
  const Clip clip = LoadClip(shared_path.string(), 0.2);
  const Model human = ReadModelFile(Models("human41.yaml"));
  test::TempDir dir;
  const std::string head =
      "format: mc.retarget\nformat_version: 1\nleft_hip: hip_l\nright_hip: hip_r\nfoot: ankle_l\n";
  test::WriteTextFile(dir.File("typo.yaml"), head +
                                                 "links:\n  - {link: pelvis, source: Hips}\n"
                                                 "  - {link: hip_l, source: LeftHipp}\n");
  const InputError typo = test::ExpectInputError([&] {
    RetargetMotion(clip.model, clip.motion, human, ReadRetargetFile(dir.File("typo.yaml")));
  });
  EXPECT_CONTAINS(typo.what(), dir.File("typo.yaml"));
  EXPECT_CONTAINS(typo.what(), "line 8");
  EXPECT_CONTAINS(typo.what(), "source 'LeftHipp' is not a link");
  EXPECT_CONTAINS(typo.what(), "did you mean 'LeftHip'?");
  test::WriteTextFile(dir.File("twice.yaml"), head +
                                                  "links:\n  - {link: pelvis, source: Hips}\n"
                                                  "  - {link: pelvis, source: Hips}\n");
  const InputError twice =
      test::ExpectInputError([&] { ReadRetargetFile(dir.File("twice.yaml")); });
  EXPECT_CONTAINS(twice.what(), "line 8");
  EXPECT_CONTAINS(twice.what(), "mapped twice");
  test::WriteTextFile(dir.File("key.yaml"), head + "links:\n  - {link: pelvis, sorce: Hips}\n");
  EXPECT_THROW(ReadRetargetFile(dir.File("key.yaml")), InputError);
}

}  // namespace
}  // namespace mc
