#include "formats/subject/bvh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "core/geometry/rotation.h"
#include "core/kinematics/kinematics.h"
#include "core/util/error.h"
#include "formats/subject/model_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::ExpectInputError;
using test::LineOf;
using test::ReplaceFirst;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const std::string kFile = "clip.bvh";

// Four joints: a 6-channel root (ZYX), a 6-channel child (ZXY) whose position
// channels repeat its OFFSET, a YXZ joint and an XZY joint, two End Sites;
// tabs and spaces mixed.
const std::string kBvh =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 1 2 3\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "\tJOINT Chest\n"
    "\t{\n"
    "  \t\tOFFSET 0 10 0\n"
    "\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\t\tJOINT Head\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 5 1\n"
    "\t\t\tCHANNELS 3 Yrotation Xrotation Zrotation\n"
    "\t\t\tEnd Site\n"
    "\t\t\t{\n"
    "\t\t\t\tOFFSET 0 3 0\n"
    "\t\t\t}\n"
    "\t\t}\n"
    "\t}\n"
    "    JOINT Leg\n"
    "    {\n"
    "        OFFSET 4 -2 0\n"
    "        CHANNELS 3 Xrotation Zrotation Yrotation\n"
    "        End Site\n"
    "        {\n"
    "            OFFSET 0 -8 0\n"
    "        }\n"
    "    }\n"
    "}\n"
    "MOTION\n"
    "Frames: 3\n"
    "Frame Time: 0.0333333\n"
    "10 90 -5 30 -20 15 0 10 0 5 10 -40 25 -35 60 -70 20 45\n"
    "11.5 91 -4.5 175 80 -170 0 10 0 -95 -30 130 -10 5 2 170 -85 -120\n"
    "12 92.25 -4 -179 -89 179 0 10 0 0 0 0 1e1 -2.5E1 +3 0 0 0\n";

std::string ReplaceAll(std::string text, const std::string& from, const std::string& to) {
  for (size_t pos = text.find(from); pos != std::string::npos;
       pos = text.find(from, pos + to.size())) {
    text.replace(pos, from.size(), to);
  }
  return text;
}

void ExpectBvhError(const std::string& text, const std::string& needle,
                    const std::vector<std::string>& words) {
  ExpectInputError([&] { ParseBvh(text, kFile); }, kFile, LineOf(text, needle), words);
}

// --- An independent reference of the BVH convention, straight from the
// channel lists and the raw numbers: a joint's rotation is the product of its
// channel rotations in channel order; its translation in the parent frame is
// its OFFSET with each position channel's value in its place; a child's
// position is the parent's plus the parent's rotation times that translation. ---
struct ReferencePose {
  std::vector<Eigen::Vector3d> position;  // file units, BVH world (Y-up)
  std::vector<Eigen::Matrix3d> rotation;
};

ReferencePose Reference(const BvhFile& bvh, int frame) {
  ReferencePose pose;
  int column = 0;
  for (size_t j = 0; j < bvh.joints.size(); ++j) {
    const BvhJoint& joint = bvh.joints[j];
    Eigen::Matrix3d local = Eigen::Matrix3d::Identity();
    Eigen::Vector3d translation = joint.offset;
    for (BvhChannel channel : joint.channels) {
      const double value = bvh.motion(frame, column++);
      const char* name = ToString(channel);
      const int axis = name[0] - 'X';
      if (std::string(name).find("rotation") != std::string::npos) {
        Eigen::Matrix3d r;
        const double c = std::cos(value * kDeg), s = std::sin(value * kDeg);
        if (axis == 0) r << 1, 0, 0, 0, c, -s, 0, s, c;
        if (axis == 1) r << c, 0, s, 0, 1, 0, -s, 0, c;
        if (axis == 2) r << c, -s, 0, s, c, 0, 0, 0, 1;
        local = local * r;
      } else {
        translation[axis] = value;
      }
    }
    if (joint.parent < 0) {
      pose.position.push_back(translation);
      pose.rotation.push_back(local);
    } else {
      const Eigen::Matrix3d& parent_rotation = pose.rotation[joint.parent];
      pose.position.push_back(pose.position[joint.parent] + parent_rotation * translation);
      pose.rotation.push_back(parent_rotation * local);
    }
  }
  return pose;
}

// Compares FK of ModelFromBvh + PoseFromBvhMotion with the reference, in
// every frame listed, for every joint (and the End Sites through the capsule
// ends, which sit at them for leaf joints).
void ExpectModelFollowsReference(const BvhFile& bvh, const BvhImportOptions& options,
                                 const std::vector<int>& frames, double tolerance_m) {
  const Model model = ModelFromBvh(bvh, options);
  const Eigen::MatrixXd poses = PoseFromBvhMotion(bvh, model, options.meters_per_unit);
  ASSERT_EQ(poses.rows(), bvh.num_frames);
  ASSERT_EQ(poses.cols(), model.num_dof());
  const Eigen::Matrix3d up = options.world_up == "z"
                                 ? Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).matrix()
                                 : Eigen::Matrix3d::Identity();
  KinematicsData data(model);
  for (int frame : frames) {
    SCOPED_TRACE("frame " + std::to_string(frame));
    const ReferencePose reference = Reference(bvh, frame);
    ForwardKinematics(model, poses.row(frame).transpose(), &data);
    for (int j = 0; j < model.num_links(); ++j) {
      SCOPED_TRACE(model.link(j).name);
      const Eigen::Vector3d expected = up * reference.position[j] * options.meters_per_unit;
      EXPECT_LT((data.link_origin_in_world[j] - expected).norm(), tolerance_m)
          << data.link_origin_in_world[j].transpose() << " vs " << expected.transpose();
      EXPECT_LT((data.world_from_link_rotation[j] - up * reference.rotation[j]).norm(), 1e-9);
      const BvhJoint& joint = bvh.joints[j];
      if (joint.end_site && model.Children(j).empty()) {
        const Eigen::Vector3d end_in_world =
            data.link_origin_in_world[j] +
            data.world_from_link_rotation[j] * model.link(j).capsule.end;
        const Eigen::Vector3d expected_end =
            up * (reference.position[j] + reference.rotation[j] * joint.end_site_offset) *
            options.meters_per_unit;
        EXPECT_LT((end_in_world - expected_end).norm(), tolerance_m);
      }
    }
  }
}

TEST(Bvh, ReadsTheHierarchyAndMotion) {
  const BvhFile bvh = ParseBvh(kBvh, kFile);
  ASSERT_EQ(bvh.joints.size(), 4u);
  EXPECT_EQ(bvh.joints[0].name, "Hips");
  EXPECT_EQ(bvh.joints[1].name, "Chest");
  EXPECT_EQ(bvh.joints[2].name, "Head");
  EXPECT_EQ(bvh.joints[3].name, "Leg");
  EXPECT_EQ(bvh.joints[0].parent, -1);
  EXPECT_EQ(bvh.joints[1].parent, 0);
  EXPECT_EQ(bvh.joints[2].parent, 1);
  EXPECT_EQ(bvh.joints[3].parent, 0);
  EXPECT_EQ(bvh.joints[0].offset, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(bvh.joints[3].offset, Eigen::Vector3d(4, -2, 0));
  const std::vector<BvhChannel> root = {BvhChannel::kXposition, BvhChannel::kYposition,
                                        BvhChannel::kZposition, BvhChannel::kZrotation,
                                        BvhChannel::kYrotation, BvhChannel::kXrotation};
  EXPECT_EQ(bvh.joints[0].channels, root);
  EXPECT_EQ(bvh.joints[1].channels.size(), 6u);
  EXPECT_EQ(bvh.joints[1].channels[4], BvhChannel::kXrotation);
  EXPECT_EQ(bvh.joints[2].channels,
            (std::vector<BvhChannel>{BvhChannel::kYrotation, BvhChannel::kXrotation,
                                     BvhChannel::kZrotation}));
  EXPECT_EQ(bvh.joints[3].channels,
            (std::vector<BvhChannel>{BvhChannel::kXrotation, BvhChannel::kZrotation,
                                     BvhChannel::kYrotation}));
  EXPECT_EQ(bvh.joints[0].first_channel, 0);
  EXPECT_EQ(bvh.joints[1].first_channel, 6);
  EXPECT_EQ(bvh.joints[2].first_channel, 12);
  EXPECT_EQ(bvh.joints[3].first_channel, 15);
  EXPECT_FALSE(bvh.joints[0].end_site);
  EXPECT_FALSE(bvh.joints[1].end_site);
  EXPECT_TRUE(bvh.joints[2].end_site);
  EXPECT_EQ(bvh.joints[2].end_site_offset, Eigen::Vector3d(0, 3, 0));
  EXPECT_EQ(bvh.joints[3].end_site_offset, Eigen::Vector3d(0, -8, 0));
  EXPECT_EQ(bvh.num_channels, 18);
  EXPECT_EQ(bvh.num_frames, 3);
  EXPECT_DOUBLE_EQ(bvh.frame_time_s, 0.0333333);
  ASSERT_EQ(bvh.motion.rows(), 3);
  ASSERT_EQ(bvh.motion.cols(), 18);
  EXPECT_DOUBLE_EQ(bvh.motion(1, 1), 91);
  EXPECT_DOUBLE_EQ(bvh.motion(2, 1), 92.25);
  EXPECT_DOUBLE_EQ(bvh.motion(2, 12), 10);   // 1e1
  EXPECT_DOUBLE_EQ(bvh.motion(2, 13), -25);  // -2.5E1
  EXPECT_DOUBLE_EQ(bvh.motion(2, 14), 3);    // +3
}

// The same skeleton, motion and frame time.
void ExpectSameBvh(const BvhFile& bvh, const BvhFile& reference) {
  ASSERT_EQ(bvh.joints.size(), reference.joints.size());
  for (size_t j = 0; j < bvh.joints.size(); ++j) {
    EXPECT_EQ(bvh.joints[j].name, reference.joints[j].name);
    EXPECT_EQ(bvh.joints[j].channels, reference.joints[j].channels);
    EXPECT_EQ(bvh.joints[j].offset, reference.joints[j].offset);
    EXPECT_EQ(bvh.joints[j].end_site, reference.joints[j].end_site);
    EXPECT_EQ(bvh.joints[j].end_site_offset, reference.joints[j].end_site_offset);
  }
  EXPECT_EQ(bvh.motion, reference.motion);
  EXPECT_NEAR(bvh.frame_time_s, reference.frame_time_s, 1e-18);
}

TEST(Bvh, LineEndsTabsAndLayoutDoNotMatter) {
  const BvhFile reference = ParseBvh(kBvh, kFile);
  std::string no_final_newline = kBvh;
  no_final_newline.pop_back();
  const std::string variants[] = {
      ReplaceAll(kBvh, "\n", "\r\n"),                                      // CRLF
      ReplaceAll(kBvh, "\n", "\r"),                                        // old Mac
      no_final_newline,                                                    // no final newline
      ReplaceAll(kBvh, "\t", "    "),                                      // spaces only
      ReplaceAll(kBvh, " ", "\t"),                                         // tabs only
      kBvh + "\n\n  \n",                                                   // trailing blank lines
      "\xEF\xBB\xBF" + ReplaceFirst(kBvh, "ROOT Hips\n{", "ROOT Hips {"),  // BOM, brace on the line
      ReplaceAll(ReplaceAll(kBvh, "\n", "\r\n"), "Frame Time: 0.0333333\r\n",
                 "Frame Time: 0.0333333\r\n\r\n"),  // a blank line before the rows
  };
  for (const std::string& text : variants) ExpectSameBvh(ParseBvh(text, kFile), reference);
}

TEST(Bvh, MixedRotationOrdersComposeInChannelOrder) {
  const BvhFile bvh = ParseBvh(kBvh, kFile);
  const EulerOrder orders[] = {EulerOrder::kZYX, EulerOrder::kZXY, EulerOrder::kYXZ,
                               EulerOrder::kXZY};
  for (int frame = 0; frame < bvh.num_frames; ++frame) {
    for (int j = 0; j < 4; ++j) {
      const BvhJoint& joint = bvh.joints[j];
      const int first_rotation = joint.first_channel + (joint.channels.size() == 6 ? 3 : 0);
      const Eigen::Vector3d angles =
          bvh.motion.row(frame).segment<3>(first_rotation).transpose() * kDeg;
      EXPECT_LT((BvhJointRotation(bvh, j, frame) - EulerToMatrix(angles, orders[j])).norm(), 1e-14);
    }
  }
  EXPECT_EQ(BvhJointTranslation(bvh, 0, 1), Eigen::Vector3d(11.5, 91, -4.5));
  EXPECT_EQ(BvhJointTranslation(bvh, 3, 1), Eigen::Vector3d(4, -2, 0));  // no position channels
}

TEST(Bvh, ModelFromBvh) {
  const BvhFile bvh = ParseBvh(kBvh, kFile);
  BvhImportOptions options;
  options.meters_per_unit = 0.02;
  options.world_up = "y";
  const Model model = ModelFromBvh(bvh, options);
  ASSERT_EQ(model.num_links(), 4);
  EXPECT_EQ(model.num_dof(), 6 + 3 * 3);
  EXPECT_EQ(model.num_markers(), 0);
  EXPECT_EQ(model.link(0).name, "Hips");
  EXPECT_EQ(model.link(0).joint.type, JointType::kFree);
  for (int j = 1; j < 4; ++j) {
    EXPECT_EQ(model.link(j).joint.type, JointType::kBall);
    EXPECT_EQ(model.link(j).parent, bvh.joints[j].parent);
    EXPECT_EQ(model.link(j).name, bvh.joints[j].name);
    EXPECT_TRUE(model.link(j).parent_from_joint.rotation.isApprox(Eigen::Quaterniond::Identity()));
    EXPECT_LT((model.link(j).parent_from_joint.translation - bvh.joints[j].offset * 0.02).norm(),
              1e-15);
  }
  // The root has position channels: its whole translation is in q.
  EXPECT_EQ(model.link(0).parent_from_joint.translation, Eigen::Vector3d::Zero());
  EXPECT_EQ(model.dof(0).name, "Hips.tx");
  EXPECT_EQ(model.dof(6).name, "Chest.rx");
  // Capsules: to the farthest child (Hips: Chest at 10 units, not Leg at 4.5),
  // or to the End Site; radius 0.15 of the length.
  EXPECT_LT((model.link(0).capsule.end - Eigen::Vector3d(0, 0.2, 0)).norm(), 1e-15);
  EXPECT_NEAR(model.link(0).capsule.radius, 0.15 * 0.2, 1e-15);
  EXPECT_LT((model.link(1).capsule.end - Eigen::Vector3d(0, 0.1, 0.02)).norm(), 1e-15);
  EXPECT_LT((model.link(2).capsule.end - Eigen::Vector3d(0, 0.06, 0)).norm(), 1e-15);
  EXPECT_LT((model.link(3).capsule.end - Eigen::Vector3d(0, -0.16, 0)).norm(), 1e-15);
  EXPECT_EQ(model.link(3).capsule.start, Eigen::Vector3d::Zero());

  // Z-up: Rx(+90 deg) on the root's parent_from_joint.
  options.world_up = "z";
  const Model z_up = ModelFromBvh(bvh, options);
  const Eigen::Matrix3d rx90 = z_up.link(0).parent_from_joint.RotationMatrix();
  EXPECT_LT((rx90 * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LT((rx90 * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitY()).norm(), 1e-15);

  // The model survives a YAML round trip.
  const Model back = ParseModelYaml(ModelToYaml(z_up), "bvh_model.yaml");
  EXPECT_EQ(back.num_dof(), z_up.num_dof());
  EXPECT_LT((back.link(0).parent_from_joint.RotationMatrix() - rx90).norm(), 1e-14);
}

TEST(Bvh, ForwardKinematicsFollowsTheBvhConvention) {
  const BvhFile bvh = ParseBvh(kBvh, kFile);
  for (const char* up : {"y", "z"}) {
    SCOPED_TRACE(up);
    BvhImportOptions options;
    options.world_up = up;
    options.meters_per_unit = 0.01;
    ExpectModelFollowsReference(bvh, options, {0, 1, 2}, 1e-12);
  }
}

TEST(Bvh, ConstantPositionChannelsAreFoldedIntoTheOffset) {
  // kBvh's Chest repeats its OFFSET in its position channels: a ball joint at
  // the offset, and one note saying so.
  {
    const BvhFile bvh = ParseBvh(kBvh, kFile);
    EXPECT_EQ(BvhTranslationKinds(bvh)[1], BvhTranslationKind::kConstant);
    EXPECT_EQ(BvhTranslationKinds(bvh)[2], BvhTranslationKind::kNone);
    const Model model = ModelFromBvh(bvh);
    EXPECT_EQ(model.link(1).joint.type, JointType::kBall);
    const std::vector<std::string> notes = BvhTranslationNotes(bvh);
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_NE(notes[0].find("1 joints have position channels that are constant"), std::string::npos)
        << notes[0];
    EXPECT_NE(notes[0].find("Chest"), std::string::npos);
    EXPECT_EQ(notes[0].find("differs"), std::string::npos) << notes[0];
  }
  // A constant that is not the OFFSET: the channels' value is the translation
  // (the file's pose), and the note says it differs.
  const std::string text = ReplaceAll(kBvh, " 0 10 0 ", " 7 3 -2 ");
  const BvhFile bvh = ParseBvh(text, kFile);
  EXPECT_EQ(BvhJointTranslation(bvh, 1, 0), Eigen::Vector3d(7, 3, -2));
  EXPECT_EQ(BvhRestTranslation(bvh, 1), Eigen::Vector3d(7, 3, -2));
  const Model model = ModelFromBvh(bvh);
  EXPECT_EQ(model.link(1).joint.type, JointType::kBall);
  EXPECT_LT(
      (model.link(1).parent_from_joint.translation - Eigen::Vector3d(0.07, 0.03, -0.02)).norm(),
      1e-15);
  const std::vector<std::string> notes = BvhTranslationNotes(bvh);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("differs from the OFFSET"), std::string::npos) << notes[0];
  ExpectModelFollowsReference(bvh, BvhImportOptions{}, {0, 1, 2}, 1e-12);
  // Without it the Chest would be 0.1 m and more away from the file's pose:
  // the reference (and the test) can tell the difference.
  const ReferencePose with = Reference(bvh, 0);
  const ReferencePose without = Reference(ParseBvh(kBvh, kFile), 0);
  EXPECT_GT((with.position[1] - without.position[1]).norm() * 0.01, 0.1);
}

// The layout of many game-studio and dataset exports: a static root and the
// body's motion in a child "Hips" joint's position channels, and every joint
// with six channels, some animated.
const std::string kStaticRootBvh =
    "HIERARCHY\n"
    "ROOT Root\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "  JOINT Hips\n"
    "  {\n"
    "    OFFSET 0 100 0\n"
    "    CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "    JOINT Spine\n"
    "    {\n"
    "      OFFSET 0 20 0\n"
    "      CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
    "      End Site\n"
    "      {\n"
    "        OFFSET 0 30 0\n"
    "      }\n"
    "    }\n"
    "    JOINT Leg\n"
    "    {\n"
    "      OFFSET 10 0 0\n"
    "      CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation\n"
    "      End Site\n"
    "      {\n"
    "        OFFSET 0 -40 0\n"
    "      }\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 3\n"
    "Frame Time: 0.0083333333333333332\n"
    "0 0 0 0 0 0  50 95 -120 10 20 30  0 21 1 5 -5 60  10 0 0 -30 40 10\n"
    "0 0 0 0 0 0  80 97 -60 -15 170 5  2 22 -1 -95 10 0  10 0 0 120 -20 -170\n"
    "0 0 0 0 0 0  110 99 0 20 -160 -30  -3 18 0 30 80 -45  10 0 0 0 0 0\n";

TEST(Bvh, AnimatedPositionChannelsBecomeTranslationCoordinates) {
  const BvhFile bvh = ParseBvh(kStaticRootBvh, kFile);
  EXPECT_DOUBLE_EQ(bvh.frame_time_s, 1.0 / 120);
  const std::vector<BvhTranslationKind> kinds = BvhTranslationKinds(bvh);
  EXPECT_EQ(kinds, (std::vector<BvhTranslationKind>{
                       BvhTranslationKind::kConstant, BvhTranslationKind::kAnimated,
                       BvhTranslationKind::kAnimated, BvhTranslationKind::kConstant}));
  for (const char* up : {"y", "z"}) {
    SCOPED_TRACE(up);
    BvhImportOptions options;
    options.world_up = up;
    const Model model = ModelFromBvh(bvh, options);
    EXPECT_EQ(model.link(1).joint.type, JointType::kFree);
    EXPECT_EQ(model.link(2).joint.type, JointType::kFree);
    EXPECT_EQ(model.link(3).joint.type, JointType::kBall);
    EXPECT_EQ(model.num_dof(), 6 + 6 + 6 + 3);
    EXPECT_EQ(model.dof(6).name, "Hips.tx");
    EXPECT_FALSE(model.dof(6).rotational);
    // The rest pose (zero q) is the OFFSET.
    EXPECT_LT((model.link(1).parent_from_joint.translation - Eigen::Vector3d(0, 1, 0)).norm(),
              1e-15);
    const Eigen::MatrixXd q = PoseFromBvhMotion(bvh, model, 0.01);
    EXPECT_LT((q.row(1).segment<3>(6).transpose() - Eigen::Vector3d(0.8, -0.03, -0.6)).norm(),
              1e-12);
    ExpectModelFollowsReference(bvh, options, {0, 1, 2}, 1e-12);
    // The scale recovered from the model's offsets is the one used.
    EXPECT_LT((PoseFromBvhMotion(bvh, model) - q).cwiseAbs().maxCoeff(), 1e-12);
  }
  const std::vector<std::string> notes = BvhTranslationNotes(bvh);
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("(Leg)"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find("2 joints below the root have animated position channels"),
            std::string::npos)
      << notes[1];
  EXPECT_NE(notes[1].find("Hips, Spine"), std::string::npos) << notes[1];
  // A model of the old shape (ball joints) is refused, not silently used.
  Model balls = ModelFromBvh(ParseBvh(kBvh, kFile));
  EXPECT_THROW(PoseFromBvhMotion(bvh, balls, 0.01), std::invalid_argument);
}

TEST(Bvh, PartialPositionChannelsKeepTheOtherOffsetComponents) {
  // Only Yposition on Spine, animated: x and z stay at the OFFSET.
  std::string text = ReplaceFirst(kStaticRootBvh,
                                  "CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation "
                                  "Zrotation",
                                  "CHANNELS 4 Yposition Yrotation Xrotation Zrotation");
  text = ReplaceFirst(text, "  0 21 1 5", "  21 5");
  text = ReplaceFirst(text, "  2 22 -1 -95", "  22 -95");
  text = ReplaceFirst(text, "  -3 18 0 30", "  18 30");
  const BvhFile bvh = ParseBvh(text, kFile);
  EXPECT_EQ(BvhJointTranslation(bvh, 2, 1), Eigen::Vector3d(0, 22, 0));
  ExpectModelFollowsReference(bvh, BvhImportOptions{}, {0, 1, 2}, 1e-12);
}

TEST(Bvh, SyntaxVariantsOfTheWild) {
  const BvhFile reference = ParseBvh(kStaticRootBvh, kFile);
  std::string no_final_newline = kStaticRootBvh;
  no_final_newline.pop_back();
  const std::string variants[] = {
      ReplaceAll(ReplaceAll(kStaticRootBvh, "  ", "\t"), "\n", "\r\n"),  // tabs, CRLF
      ReplaceAll(no_final_newline, "\n", "\r\n"),                        // CRLF, no final one
      ReplaceAll(kStaticRootBvh, "End Site", "End site"),                // lower-case site
      ReplaceAll(kStaticRootBvh, "End Site\n      {", "End Site {"),     // brace on the line
      ReplaceAll(kStaticRootBvh, "End Site\n", "End Site  \t\n"),        // trailing blanks
      ReplaceAll(kStaticRootBvh, "Frame Time: 0.0083333333333333332",
                 "Frame Time:\t0.00833333333333333321768510160"),  // many digits, a tab
      ReplaceAll(kStaticRootBvh, "Frames: 3", "Frames:3"),
      ReplaceAll(kStaticRootBvh, "  50 95 -120", "\t50.000000\t95.0000\t-1.2e2"),
  };
  for (const std::string& text : variants) {
    SCOPED_TRACE(text.substr(text.find("End"), 40));
    ExpectSameBvh(ParseBvh(text, kFile), reference);
  }
}

TEST(Bvh, ThreeChannelRoot) {
  std::string text =
      ReplaceFirst(kBvh, "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation",
                   "CHANNELS 3 Zrotation Yrotation Xrotation");
  // Drop the root's three position values from every row.
  text = ReplaceFirst(text, "10 90 -5 30", "30");
  text = ReplaceFirst(text, "11.5 91 -4.5 175", "175");
  text = ReplaceFirst(text, "12 92.25 -4 -179", "-179");
  const BvhFile bvh = ParseBvh(text, kFile);
  EXPECT_EQ(bvh.num_channels, 15);
  BvhImportOptions options;
  options.world_up = "y";
  const Model model = ModelFromBvh(bvh, options);
  EXPECT_EQ(model.link(0).joint.type, JointType::kFree);
  EXPECT_LT(
      (model.link(0).parent_from_joint.translation - Eigen::Vector3d(0.01, 0.02, 0.03)).norm(),
      1e-15);
  const Eigen::MatrixXd poses = PoseFromBvhMotion(bvh, model);
  EXPECT_EQ(poses.block(0, 0, 3, 3), Eigen::MatrixXd::Zero(3, 3));
  ExpectModelFollowsReference(bvh, options, {0, 1, 2}, 1e-12);
  options.world_up = "z";
  ExpectModelFollowsReference(bvh, options, {0, 1, 2}, 1e-12);
}

TEST(Bvh, RotationVectorsAreUnwrapped) {
  // The root turns about Y by 20 degrees per frame, 40 frames: 780 degrees.
  std::string text =
      "HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Yrotation "
      "Xrotation Zrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 40\nFrame Time: "
      "0.01\n";
  for (int f = 0; f < 40; ++f) text += "0 0 0 " + std::to_string(20 * f) + " 0 0\n";
  const BvhFile bvh = ParseBvh(text, kFile);
  const Model model = ModelFromBvh(bvh);
  const Eigen::MatrixXd poses = PoseFromBvhMotion(bvh, model, 0.01);
  for (int f = 0; f < 40; ++f) {
    const Eigen::Vector3d r = poses.row(f).segment<3>(3).transpose();
    EXPECT_LT((ExpSO3(r) - BvhJointRotation(bvh, 0, f)).norm(), 1e-12);
    // The curve keeps counting: r = (0, 20 f deg, 0).
    EXPECT_NEAR(r.y(), 20 * f * kDeg, 1e-9) << f;
    if (f > 0) {
      EXPECT_LT((r - poses.row(f - 1).segment<3>(3).transpose()).norm(), 20 * kDeg + 1e-9);
    }
  }
}

TEST(Bvh, UnwrappingNearPiDoesNotFlip) {
  // A tilted axis rocking around |r| = pi: principal rotation vectors would
  // jump from +pi u to -pi u; the unwrapped curve stays continuous.
  std::string text =
      "HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd "
      "Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 60\nFrame Time: 0.01\n";
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 0.8, -0.5).normalized();
  std::vector<Eigen::Matrix3d> rotations;
  for (int f = 0; f < 60; ++f) {
    const double angle = kPi + 0.3 * std::sin(f * 0.4);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis).matrix();
    rotations.push_back(r);
    const Eigen::Vector3d zxy = MatrixToEuler(r, EulerOrder::kZXY) / kDeg;
    char row[128];
    std::snprintf(row, sizeof(row), "%.17g %.17g %.17g\n", zxy[0], zxy[1], zxy[2]);
    text += row;
  }
  const BvhFile bvh = ParseBvh(text, kFile);
  const Model model = ModelFromBvh(bvh);
  const Eigen::MatrixXd poses = PoseFromBvhMotion(bvh, model, 0.01);
  for (int f = 0; f < 60; ++f) {
    const Eigen::Vector3d r = poses.row(f).segment<3>(3).transpose();
    EXPECT_LT((ExpSO3(r) - rotations[f]).norm(), 1e-9);
    if (f > 0) {
      EXPECT_LT((r - poses.row(f - 1).segment<3>(3).transpose()).norm(), 0.2) << "frame " << f;
    }
  }
}

TEST(Bvh, RepeatedJointNamesBecomeUniqueLinks) {
  const std::string text =
      ReplaceAll(ReplaceAll(kBvh, "JOINT Head", "JOINT Part"), "JOINT Leg", "JOINT Part");
  const Model model = ModelFromBvh(ParseBvh(text, kFile));
  EXPECT_EQ(model.link(2).name, "Part");
  EXPECT_EQ(model.link(3).name, "Part_2");
}

TEST(Bvh, OptionsAndModelMismatch) {
  const BvhFile bvh = ParseBvh(kBvh, kFile);
  BvhImportOptions options;
  EXPECT_NO_THROW(options.Validate());
  options.meters_per_unit = 0;
  EXPECT_CONTAINS(test::ExpectOptionsError([&] { ModelFromBvh(bvh, options); }),
                  "BvhImportOptions.meters_per_unit");
  options = BvhImportOptions{};
  options.world_up = "x";
  EXPECT_CONTAINS(test::ExpectOptionsError([&] { ModelFromBvh(bvh, options); }),
                  "BvhImportOptions.world_up");

  // The pose conversion needs the BVH's own skeleton.
  const Model model = ModelFromBvh(bvh);
  const BvhFile three = ParseBvh(
      "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\nMOTION\n"
      "Frames: 1\nFrame Time: 0.1\n1 2 3\n",
      kFile);
  EXPECT_THROW(PoseFromBvhMotion(three, model, 0.01), std::invalid_argument);
  // Without any non-zero offset the unit cannot be recovered from the model.
  EXPECT_THROW(PoseFromBvhMotion(three, ModelFromBvh(three)), std::invalid_argument);
  EXPECT_NO_THROW(PoseFromBvhMotion(three, ModelFromBvh(three), 0.01));
  // The recovered unit is the one the model was made with.
  BvhImportOptions cmu;
  cmu.meters_per_unit = 0.056444;
  const Model cmu_model = ModelFromBvh(bvh, cmu);
  EXPECT_LT((PoseFromBvhMotion(bvh, cmu_model) - PoseFromBvhMotion(bvh, cmu_model, 0.056444))
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
}

// --- Malformed files: InputError with the file and the line. ---

TEST(BvhErrors, MissingClosingBrace) {
  // Remove the root's closing brace: MOTION arrives inside the root.
  const std::string text = ReplaceFirst(kBvh, "    }\n}\nMOTION", "    }\nMOTION");
  ExpectBvhError(text, "MOTION", {"MOTION inside joint 'Hips'", "line 2", "unbalanced braces"});
}

TEST(BvhErrors, FileEndsInsideAJoint) {
  const std::string text = kBvh.substr(0, kBvh.find("\t\t\tEnd Site"));
  ExpectInputError([&] { ParseBvh(text, kFile); }, kFile,
                   LineOf(text, "Yrotation Xrotation Zrotation"),
                   {"the file ends inside joint 'Head'", "opened at line 10", "unbalanced braces"});
}

TEST(BvhErrors, ExtraClosingBrace) {
  const std::string text = ReplaceFirst(kBvh, "}\nMOTION", "}\n}\nMOTION");
  ExpectInputError([&] { ParseBvh(text, kFile); }, kFile, LineOf(text, "MOTION") - 1,
                   {"expected MOTION", "one '}' too many"});
}

TEST(BvhErrors, ChannelCountLargerThanTheList) {
  const std::string text = ReplaceFirst(kBvh, "CHANNELS 3 Yrotation Xrotation Zrotation",
                                        "CHANNELS 4 Yrotation Xrotation Zrotation");
  ExpectBvhError(text, "CHANNELS 4", {"joint 'Head'", "declares 4 channels but lists 3"});
}

TEST(BvhErrors, ChannelCountSmallerThanTheList) {
  const std::string text = ReplaceFirst(kBvh, "CHANNELS 3 Xrotation Zrotation Yrotation",
                                        "CHANNELS 2 Xrotation Zrotation Yrotation");
  ExpectBvhError(text, "CHANNELS 2", {"'Yrotation'", "joint 'Leg'", "count is smaller"});
}

TEST(BvhErrors, BadChannelCountAndDuplicateChannel) {
  ExpectBvhError(ReplaceFirst(kBvh, "CHANNELS 3 Xrotation", "CHANNELS three Xrotation"), "three",
                 {"CHANNELS count of joint 'Leg' is not a whole number"});
  ExpectBvhError(ReplaceFirst(kBvh, "CHANNELS 3 Xrotation Zrotation Yrotation",
                              "CHANNELS 3 Xrotation Zrotation Xrotation"),
                 "Xrotation Zrotation Xrotation", {"listed twice", "joint 'Leg'"});
}

TEST(BvhErrors, FrameRowWithTooFewValues) {
  const std::string text = ReplaceFirst(kBvh, " 170 -85 -120\n", " 170 -85\n");
  ExpectBvhError(text, "170 -85", {"frame row 2 has 17 values", "18 channels"});
}

TEST(BvhErrors, FrameRowWithTooManyValues) {
  const std::string text = ReplaceFirst(kBvh, " 170 -85 -120\n", " 170 -85 -120 7\n");
  ExpectBvhError(text, "170 -85", {"frame row 2 has 19 values"});
}

TEST(BvhErrors, NotANumberInARow) {
  const std::string text = ReplaceFirst(kBvh, " 170 -85 -120\n", " 170 -8x5 -120\n");
  ExpectBvhError(text, "-8x5", {"value 17 of frame row 2 is not a finite number", "'-8x5'"});
  // With the column.
  try {
    ParseBvh(text, kFile);
  } catch (const InputError& e) {
    EXPECT_NE(e.place().find("column"), std::string::npos);
  }
  ExpectBvhError(ReplaceFirst(kBvh, " 170 -85 -120\n", " 170 nan -120\n"), "170 nan", {"'nan'"});
}

TEST(BvhErrors, FramesCountAboveTheRows) {
  const std::string text = ReplaceFirst(kBvh, "Frames: 3", "Frames: 4");
  ExpectBvhError(text, "Frames:", {"'Frames: 4' but the file has 3 frame rows"});
}

TEST(BvhErrors, FramesCountBelowTheRows) {
  const std::string text = ReplaceFirst(kBvh, "Frames: 3", "Frames: 2");
  ExpectBvhError(text, "92.25", {"more frame rows than 'Frames: 2'"});
}

TEST(BvhErrors, MissingMotion) {
  const std::string text = kBvh.substr(0, kBvh.find("MOTION"));
  // Reported at the last line, the root's closing brace.
  const int last_line = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  ExpectInputError([&] { ParseBvh(text, kFile); }, kFile, last_line, {"no MOTION section"});
}

TEST(BvhErrors, HeaderMistakes) {
  ExpectBvhError(ReplaceFirst(kBvh, "HIERARCHY", "HIERARCHIE"), "HIERARCHIE",
                 {"expected HIERARCHY"});
  ExpectBvhError(ReplaceFirst(kBvh, "ROOT Hips", "JOINT Hips"), "JOINT Hips", {"expected ROOT"});
  ExpectBvhError(ReplaceFirst(kBvh, "Frame Time: 0.0333333", "Frame Time: 0"), "Frame Time",
                 {"frame time '0' is not a positive number"});
  ExpectBvhError(ReplaceFirst(kBvh, "Frames: 3", "Frames: -3"), "Frames", {"frame count '-3'"});
  ExpectBvhError(ReplaceFirst(kBvh, "Frames: 3", "Frame: 3"), "Frame: 3", {"expected 'Frames:'"});
  ExpectInputError([] { ParseBvh("", kFile); }, kFile, 1, {"the file is empty"});
}

TEST(BvhErrors, HierarchyMistakes) {
  ExpectBvhError(ReplaceFirst(kBvh, "OFFSET 4 -2 0", "OFFSET 4 -2 zero"), "zero",
                 {"OFFSET value 3 is not a finite number"});
  ExpectBvhError(ReplaceFirst(kBvh, "        OFFSET 4 -2 0\n", ""), "        End Site",
                 {"joint 'Leg' has no OFFSET before its End Site"});
  ExpectBvhError(ReplaceFirst(kBvh, "  \t\tOFFSET 0 10 0\n", ""), "JOINT Head",
                 {"joint 'Chest' has no OFFSET before its first child"});
}

TEST(BvhErrors, MissingOffsetIsReportedAtTheClosingBrace) {
  const std::string text = ReplaceFirst(kBvh, "\t\t\t\tOFFSET 0 3 0\n", "");
  ExpectInputError([&] { ParseBvh(text, kFile); }, kFile, LineOf(text, "\t\t\tEnd Site") + 2,
                   {"the End Site of joint 'Head'", "has no OFFSET"});
}

TEST(BvhErrors, MoreStructureMistakes) {
  ExpectBvhError(ReplaceFirst(kBvh, "\t\t\t\tOFFSET 0 3 0\n",
                              "\t\t\t\tOFFSET 0 3 0\n\t\t\t\tCHANNELS 1 Xrotation\n"),
                 "CHANNELS 1", {"CHANNELS in the End Site of joint 'Head'"});
  ExpectInputError(
      [] {
        ParseBvh(ReplaceFirst(kBvh, "\tOFFSET 1 2 3\n", "\tOFFSET 1 2 3\n\tOFFSET 1 2 3\n"), kFile);
      },
      kFile, 5, {"a second OFFSET in joint 'Hips'"});
  ExpectBvhError(ReplaceFirst(kBvh, "MOTION\n", "ROOT Other\n{\nOFFSET 0 0 0\n}\nMOTION\n"),
                 "ROOT Other", {"a second ROOT"});
  ExpectBvhError(ReplaceFirst(kBvh, "    JOINT Leg\n    {", "    JOINT Leg\n    ("), "    (",
                 {"expected '{' after JOINT Leg"});
  ExpectBvhError(ReplaceFirst(kBvh, "    JOINT Leg\n", "    JOINT\n"), "    JOINT",
                 {"JOINT without a name"});
  ExpectBvhError(ReplaceFirst(kBvh, "        CHANNELS 3 Xrotation", "        CHANNEL 3 Xrotation"),
                 "CHANNEL 3", {"unexpected 'CHANNEL' in joint 'Leg'"});
}

// No input crashes the reader: random damage either still parses or raises
// InputError.
TEST(BvhErrors, DamagedFilesNeverCrash) {
  std::mt19937 rng(99);
  const std::string alphabet = "{}\n\r\t -.0123456789eEJOINTEndSiteCHANNELSXrotation";
  int refused = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const std::string text = test::DamageText(kBvh, alphabet, 3, rng);
    try {
      const BvhFile bvh = ParseBvh(text, kFile);
      const Model model = ModelFromBvh(bvh);
      const Eigen::MatrixXd poses = PoseFromBvhMotion(bvh, model, 0.01);
      EXPECT_TRUE(poses.allFinite());
    } catch (const InputError& error) {
      ++refused;
      EXPECT_EQ(error.file(), kFile);
      EXPECT_EQ(error.place().rfind("line ", 0), 0u) << error.what();
    } catch (const std::exception& other) {
      ADD_FAILURE() << "not an InputError: " << other.what() << "\n" << text;
    }
  }
  EXPECT_GT(refused, 1000);
}

TEST(BvhErrors, ReadBvhFileNamesTheFile) {
  test::TempDir dir;
  const std::string path = dir.File("broken.bvh");
  const std::string text = ReplaceFirst(kBvh, "Frames: 3", "Frames: 5");
  test::WriteTextFile(path, text);
  ExpectInputError([&] { ReadBvhFile(path); }, path, LineOf(text, "Frames:"), {"Frames: 5"});
  try {
    ReadBvhFile(dir.File("absent.bvh"));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir.File("absent.bvh"));
  }
}

// --- Real data: CMU subject 131 (cgspeed conversion). ---

void CheckCmuClip(const std::filesystem::path& path, int expected_frames) {
  const BvhFile bvh = ReadBvhFile(path.string());
  ASSERT_EQ(bvh.joints.size(), 31u);
  EXPECT_EQ(bvh.num_channels, 96);
  EXPECT_EQ(bvh.num_frames, expected_frames);
  EXPECT_EQ(bvh.motion.rows(), expected_frames);
  EXPECT_NEAR(bvh.frame_time_s, 1.0 / 120, 1e-6);
  auto joint = [&](const std::string& name) -> const BvhJoint& {
    for (const BvhJoint& j : bvh.joints) {
      if (j.name == name) return j;
    }
    ADD_FAILURE() << "no joint " << name;
    return bvh.joints[0];
  };
  // Mixed orders: legs and spine ZYX, arms ZXY.
  const std::vector<BvhChannel> zyx = {BvhChannel::kZrotation, BvhChannel::kYrotation,
                                       BvhChannel::kXrotation};
  const std::vector<BvhChannel> zxy = {BvhChannel::kZrotation, BvhChannel::kXrotation,
                                       BvhChannel::kYrotation};
  EXPECT_EQ(joint("LeftHip").channels, zyx);
  EXPECT_EQ(joint("Chest").channels, zyx);
  EXPECT_EQ(joint("LeftShoulder").channels, zxy);
  EXPECT_EQ(joint("RThumb").channels, zxy);
  EXPECT_EQ(bvh.joints[0].channels.size(), 6u);
  int zyx_count = 0, zxy_count = 0;
  for (const BvhJoint& j : bvh.joints) {
    const std::vector<BvhChannel> rotations(j.channels.end() - 3, j.channels.end());
    zyx_count += rotations == zyx;
    zxy_count += rotations == zxy;
  }
  EXPECT_EQ(zyx_count + zxy_count, 31);
  EXPECT_EQ(zxy_count, 12);
  EXPECT_LT((joint("LeftKnee").offset - Eigen::Vector3d(2.49329, -6.85026, 0)).norm(), 1e-12);
  EXPECT_TRUE(joint("LeftToe").end_site);

  BvhImportOptions options;
  options.meters_per_unit = 0.056444;
  const Model model = ModelFromBvh(bvh, options);
  EXPECT_EQ(model.num_dof(), 6 + 30 * 3);
  EXPECT_EQ(model.num_links(), 31);
  const Eigen::MatrixXd poses = PoseFromBvhMotion(bvh, model);
  ASSERT_EQ(poses.rows(), expected_frames);
  EXPECT_TRUE(poses.allFinite());
  // The subject is about human-sized: head end well above the toes in Z-up.
  KinematicsData data(model);
  ForwardKinematics(model, poses.row(0).transpose(), &data);
  const double head_z = data.link_origin_in_world[model.FindLink("Head")].z();
  const double toe_z = data.link_origin_in_world[model.FindLink("LeftToe")].z();
  EXPECT_GT(head_z - toe_z, 1.2);
  EXPECT_LT(head_z - toe_z, 2.2);
  // Unwrapped curves: wherever a joint turns little from one frame to the
  // next, its rotation vector moves little too (a flip between equivalent
  // vectors near |r| = pi would move it by ~2 pi). Where the data itself
  // jumps (CMU's thumbs flip by ~180 degrees in some frames) the vector may
  // jump. Every frame's vector gives exactly the BVH rotation.
  int small_turns = 0;
  for (int j = 0; j < model.num_links(); ++j) {
    const int first = model.link(j).first_dof + (j == 0 ? 3 : 0);
    for (int f = 0; f < poses.rows(); ++f) {
      const Eigen::Vector3d r = poses.row(f).segment<3>(first).transpose();
      const Eigen::Matrix3d rotation = BvhJointRotation(bvh, j, f);
      ASSERT_LT((ExpSO3(r) - rotation).norm(), 1e-9) << model.link(j).name << " frame " << f;
      if (f == 0) continue;
      const double turn = LogSO3(BvhJointRotation(bvh, j, f - 1).transpose() * rotation).norm();
      if (turn < 0.3) {
        ++small_turns;
        // d r = Jr^-1(r) w: |Jr^-1| = max(1, (|r|/2) / sin(|r|/2)) for |r| < 2 pi.
        const Eigen::Vector3d previous = poses.row(f - 1).segment<3>(first).transpose();
        const double half = 0.5 * std::max(r.norm(), previous.norm());
        ASSERT_LT(half, kPi - 0.3) << model.link(j).name << " frame " << f;
        const double gain = half < 1e-6 ? 1.0 : std::max(1.0, half / std::sin(half));
        EXPECT_LT((r - previous).norm(), 1.2 * gain * turn + 1e-9)
            << model.link(j).name << " frame " << f;
      }
    }
  }
  EXPECT_GT(small_turns, 25 * (expected_frames - 1));
  // FK of the model against the hand-computed BVH chain, every joint, a few frames.
  for (const char* up : {"y", "z"}) {
    options.world_up = up;
    ExpectModelFollowsReference(bvh, options, {0, expected_frames / 2, expected_frames - 1}, 1e-9);
  }
}

TEST(BvhSharedData, Cmu131_01) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_01.bvh");
  CheckCmuClip(shared_path, 994);
}

TEST(BvhSharedData, Cmu131_02) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_02.bvh");
  CheckCmuClip(shared_path, 1247);
}

// One joint, one frame, computed by hand from the numbers in the file: the
// left wrist of cmu_131_01 in frame 0 (Y-up, file units), through the chain
// Hips -> lowerback -> Chest -> Chest2 -> LeftCollar -> LeftShoulder ->
// LeftElbow -> LeftWrist.
TEST(BvhSharedData, LeftWristByHand) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_01.bvh");
  const BvhFile bvh = ReadBvhFile(shared_path.string());
  const char* chain[] = {"Hips",       "lowerback",    "Chest",     "Chest2",
                         "LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist"};
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  int wrist = -1;
  for (const char* name : chain) {
    int j = 0;
    while (bvh.joints[j].name != name) ++j;
    const BvhJoint& joint = bvh.joints[j];
    Eigen::Matrix3d local = Eigen::Matrix3d::Identity();
    for (size_t c = 0; c < joint.channels.size(); ++c) {
      const double angle = bvh.motion(0, joint.first_channel + static_cast<int>(c)) * kDeg;
      switch (joint.channels[c]) {
        case BvhChannel::kXrotation:
          local *= Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).matrix();
          break;
        case BvhChannel::kYrotation:
          local *= Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).matrix();
          break;
        case BvhChannel::kZrotation:
          local *= Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).matrix();
          break;
        default:
          break;
      }
    }
    if (joint.parent < 0) {
      position = Eigen::Vector3d(bvh.motion(0, 0), bvh.motion(0, 1), bvh.motion(0, 2));
    } else {
      position += rotation * joint.offset;
    }
    rotation = rotation * local;
    wrist = j;
  }
  // The root position of frame 0 as written in the file.
  EXPECT_DOUBLE_EQ(bvh.motion(0, 0), 5.23);
  EXPECT_DOUBLE_EQ(bvh.motion(0, 1), 16.9002);
  EXPECT_DOUBLE_EQ(bvh.motion(0, 2), -33.8986);

  BvhImportOptions options;
  options.meters_per_unit = 0.056444;
  options.world_up = "z";
  const Model model = ModelFromBvh(bvh, options);
  const Eigen::MatrixXd poses = PoseFromBvhMotion(bvh, model);
  KinematicsData data(model);
  ForwardKinematics(model, poses.row(0).transpose(), &data);
  // Z-up world: (x, y, z)_bvh -> (x, -z, y).
  const Eigen::Vector3d expected =
      Eigen::Vector3d(position.x(), -position.z(), position.y()) * 0.056444;
  EXPECT_LT((data.link_origin_in_world[wrist] - expected).norm(), 1e-9)
      << data.link_origin_in_world[wrist].transpose() << " vs " << expected.transpose();
}

}  // namespace
}  // namespace mc
