// BVH writing: structure, conventions, and the round trip through the
// project's BVH reader (formats/subject/bvh.h): pose -> BVH -> ReadBvhFile +
// ModelFromBvh + PoseFromBvhMotion -> forward kinematics reproduces every
// link origin in every frame.

#include "tools/mc-export/bvh_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "core/geometry/rotation.h"
#include "formats/subject/bvh.h"
#include "tests/support/bvh_clips.h"
#include "tests/tools/mc-export/export_test_util.h"

namespace mc {
namespace {

constexpr EulerOrder kAllOrders[] = {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ,
                                     EulerOrder::kYZX, EulerOrder::kZXY, EulerOrder::kZYX};

// The largest distance (m) between the model's link origins and those of the
// model and poses read back from `text`, over all frames and links.
double RoundTripError(const Model& model, const Eigen::MatrixXd& q, const std::string& text,
                      const BvhWriteOptions& options) {
  const BvhFile bvh = ParseBvh(text, "export.bvh");
  BvhImportOptions import;
  import.meters_per_unit = 1.0 / options.units_per_meter;
  import.world_up = options.up_axis;
  const Model back = ModelFromBvh(bvh, import);
  const Eigen::MatrixXd q_back = PoseFromBvhMotion(bvh, back, import.meters_per_unit);
  EXPECT_EQ(back.num_links(), model.num_links());
  EXPECT_EQ(q_back.rows(), q.rows());
  const std::vector<std::string> names = BvhJointNames(model);
  const auto expected = test::LinkOrigins(model, q);
  const auto actual = test::LinkOrigins(back, q_back);
  double worst = 0;
  for (int l = 0; l < model.num_links(); ++l) {
    const int b = back.FindLink(names[l]);
    EXPECT_GE(b, 0) << names[l];
    if (b < 0) continue;
    for (Eigen::Index t = 0; t < q.rows(); ++t) {
      worst = std::max(worst, (expected[t][l] - actual[t][b]).norm());
    }
  }
  return worst;
}

TEST(BvhWriterTest, RoundTripEveryOrderAndUpAxis) {
  const Model model = test::RepoModel("human41");
  const Eigen::MatrixXd q = test::Motion(model, 1.0);
  for (EulerOrder order : kAllOrders) {
    for (const char* up : {"z", "y"}) {
      BvhWriteOptions options;
      options.rotation_order = order;
      options.up_axis = up;
      const std::string text = BvhText(model, q, 1.0 / 30, options);
      EXPECT_LT(RoundTripError(model, q, text, options), 1e-6) << ToString(order) << " up " << up;
    }
  }
}

TEST(BvhWriterTest, RoundTripEveryModelAndUnit) {
  for (const char* name : {"human20", "human34", "human41", "human115"}) {
    const Model model = test::RepoModel(name);
    const Eigen::MatrixXd q = test::Motion(model, 1.0, 7);
    for (double units_per_meter : {1.0, 100.0, 1000.0}) {
      BvhWriteOptions options;
      options.units_per_meter = units_per_meter;
      const std::string text = BvhText(model, q, 1.0 / 30, options);
      EXPECT_LT(RoundTripError(model, q, text, options), 1e-6)
          << name << " units per metre " << units_per_meter;
    }
  }
}

// parent_from_joint rotations (the BVH importer's Z-up root, or any
// orientation of a model) are folded into the exported rotations.
TEST(BvhWriterTest, RoundTripWithJointOrientations) {
  for (const char* name : {"human41", "human115"}) {
    const Model model = test::WithRandomOrientations(test::RepoModel(name), 5);
    const Eigen::MatrixXd q = test::Motion(model, 1.0, 3);
    for (EulerOrder order : {EulerOrder::kZXY, EulerOrder::kXYZ}) {
      for (const char* up : {"z", "y"}) {
        BvhWriteOptions options;
        options.rotation_order = order;
        options.up_axis = up;
        const std::string text = BvhText(model, q, 1.0 / 30, options);
        EXPECT_LT(RoundTripError(model, q, text, options), 1e-6)
            << name << " " << ToString(order) << " up " << up;
      }
    }
  }
}

TEST(BvhWriterTest, HierarchyConventions) {
  const Model model = test::RepoModel("human41");
  const Eigen::MatrixXd q = test::Motion(model, 0.5);
  BvhWriteOptions options;
  options.rotation_order = EulerOrder::kYXZ;
  const std::string text = BvhText(model, q, 1.0 / 120, options);
  EXPECT_EQ(text.rfind("HIERARCHY\nROOT pelvis\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition "
                       "Yposition Zposition Yrotation Xrotation Zrotation\n",
                       0),
            0u)
      << text.substr(0, 200);
  EXPECT_EQ(text.find('\r'), std::string::npos);
  EXPECT_NE(static_cast<unsigned char>(text[0]), 0xEF);  // no UTF-8 BOM
  EXPECT_EQ(text.back(), '\n');

  const BvhFile bvh = ParseBvh(text, "export.bvh");
  ASSERT_EQ(static_cast<int>(bvh.joints.size()), model.num_links());
  int leaves = 0, end_sites = 0;
  std::map<std::string, int> names;
  for (const BvhJoint& joint : bvh.joints) {
    ++names[joint.name];
    const int link = model.FindLink(joint.name);
    ASSERT_GE(link, 0) << joint.name;
    EXPECT_EQ(joint.channels.size(), joint.parent < 0 ? 6u : 3u) << joint.name;
    const size_t first_rotation = joint.parent < 0 ? 3 : 0;
    EXPECT_EQ(joint.channels[first_rotation], BvhChannel::kYrotation);
    EXPECT_EQ(joint.channels[first_rotation + 1], BvhChannel::kXrotation);
    EXPECT_EQ(joint.channels[first_rotation + 2], BvhChannel::kZrotation);
    if (joint.parent >= 0) {
      EXPECT_EQ(bvh.joints[joint.parent].name, model.link(model.link(link).parent).name);
      // Y-up: world (x, y, z) is written as (x, z, -y)
      const Eigen::Vector3d t = model.link(link).parent_from_joint.translation * 100;
      EXPECT_LT((joint.offset - Eigen::Vector3d(t.x(), t.z(), -t.y())).norm(), 1e-9);
    } else {
      EXPECT_EQ(joint.offset, Eigen::Vector3d::Zero());
    }
    if (model.Children(link).empty()) ++leaves;
    if (joint.end_site) {
      ++end_sites;
      EXPECT_TRUE(model.Children(link).empty()) << joint.name;
      EXPECT_GT(joint.end_site_offset.norm(), 0) << joint.name;
    }
  }
  EXPECT_EQ(end_sites, leaves);
  EXPECT_EQ(names.size(), bvh.joints.size());  // unique
  EXPECT_EQ(bvh.num_frames, q.rows());
  EXPECT_NEAR(bvh.frame_time_s, 1.0 / 120, 1e-6 / 120);  // >= 6 significant digits
  EXPECT_NE(text.find("Frame Time: 0.00833333333\n"), std::string::npos);
}

// Hinge and universal joints still get three rotation channels, whose
// rotation is exactly the joint's (in the Y-up axes: C * R * C^T).
TEST(BvhWriterTest, HingeAndUniversalJointsAsThreeChannels) {
  const Model model = test::RepoModel("human41");
  const Eigen::MatrixXd q = test::Motion(model, 1.0);
  const std::string text = BvhText(model, q, 1.0 / 30, {});
  const BvhFile bvh = ParseBvh(text, "export.bvh");
  const Eigen::Matrix3d c = BvhFromWorld("z");  // the default: joint frames turned to Y-up
  int checked = 0;
  for (int j = 0; j < static_cast<int>(bvh.joints.size()); ++j) {
    const int link = model.FindLink(bvh.joints[j].name);
    const JointType type = model.link(link).joint.type;
    if (type != JointType::kHinge && type != JointType::kUniversal) continue;
    ++checked;
    EXPECT_EQ(bvh.joints[j].channels.size(), 3u);
    for (int t = 0; t < bvh.num_frames; ++t) {
      const Eigen::Matrix3d expected =
          c * LinkLocalRotation(model, link, q.row(t).transpose()) * c.transpose();
      EXPECT_LT((BvhJointRotation(bvh, j, t) - expected).norm(), 1e-8);
    }
  }
  EXPECT_GT(checked, 4);
}

// A root turning by three full turns about the first axis of the order (with
// a wobble about the last, so that every angle moves but the middle one stays
// far from gimbal lock): the Euler curves keep counting (no jump by 360
// degrees between frames) and reach beyond 1000 degrees.
TEST(BvhWriterTest, EulerAnglesAreUnwrapped) {
  const Model model = test::RepoModel("human20");
  const int frames = 300;
  for (EulerOrder order : kAllOrders) {
    Eigen::MatrixXd q(frames, model.num_dof());
    const Eigen::Vector3d turn_axis = Eigen::Vector3d::Unit(EulerAxis(order, 0));
    const Eigen::Vector3d wobble_axis = Eigen::Vector3d::Unit(EulerAxis(order, 2));
    for (int t = 0; t < frames; ++t) {
      q.row(t) = model.DefaultPose().transpose();
      const double angle = 6 * M_PI * t / (frames - 1);
      const Eigen::Matrix3d r =
          ExpSO3(turn_axis * angle) * ExpSO3(wobble_axis * 0.3 * std::sin(angle));
      q.block<1, 3>(t, 3) = LogSO3(r).transpose();
    }
    BvhWriteOptions options;
    options.rotation_order = order;
    options.up_axis = "y";
    const std::string text = BvhText(model, q, 1.0 / 30, options);
    const BvhFile bvh = ParseBvh(text, "turn.bvh");
    double largest = 0, largest_step = 0;
    for (int t = 0; t < frames; ++t) {
      for (int c = 3; c < bvh.num_channels; ++c) {
        largest = std::max(largest, std::abs(bvh.motion(t, c)));
        if (t > 0) {
          largest_step = std::max(largest_step, std::abs(bvh.motion(t, c) - bvh.motion(t - 1, c)));
        }
      }
    }
    EXPECT_GT(largest, 1000) << ToString(order);
    EXPECT_LT(largest_step, 10) << ToString(order);
    EXPECT_LT(RoundTripError(model, q, text, options), 1e-6) << ToString(order);
  }
}

// In the default pose every rotation channel is zero: the skeleton stands
// upright in the Y-up BVH world with either up axis.
TEST(BvhWriterTest, DefaultPoseIsTheRestPose) {
  const Model model = test::RepoModel("human41");
  const Eigen::MatrixXd q = model.DefaultPose().transpose();
  for (const char* up : {"z", "y"}) {
    BvhWriteOptions options;
    options.up_axis = up;
    const BvhFile bvh = ParseBvh(BvhText(model, q, 1.0 / 30, options), "rest.bvh");
    for (int c = 3; c < bvh.num_channels; ++c) EXPECT_NEAR(bvh.motion(0, c), 0, 1e-9) << c;
  }
  // with up z the pelvis (0.95 m up in the world) is 95 cm up BVH's +Y
  const BvhFile bvh = ParseBvh(BvhText(model, q, 1.0 / 30, {}), "rest.bvh");
  EXPECT_NEAR(bvh.motion(0, 1), 95, 1e-9);
}

TEST(BvhWriterTest, RefusesWhatBvhCannotHold) {
  Model model;
  Link root;
  root.name = "base";
  root.joint.type = JointType::kFree;
  model.AddLink(root);
  Model ok = test::RepoModel("human20");
  EXPECT_THROW(BvhText(ok, Eigen::MatrixXd::Zero(2, ok.num_dof() + 1), 0.01, {}),
               std::invalid_argument);
  EXPECT_THROW(BvhFromWorld("x"), std::invalid_argument);
}

// BVH joints with position channels (mc-import makes the animated ones free
// joints) are written back with position channels: the file reproduces the
// imported pose, for every order and both up axes.
TEST(BvhWriterTest, TranslatingJointsBelowTheRootGetPositionChannels) {
  for (test::BvhClipLayout layout :
       {test::BvhClipLayout::kGameStudio, test::BvhClipLayout::kAnimatedEverywhere}) {
    const BvhFile bvh = ParseBvh(test::MakeBvhClip(layout, 20), "clip.bvh");
    for (const char* up : {"z", "y"}) {
      BvhImportOptions import;
      import.world_up = up;
      const Model model = ModelFromBvh(bvh, import);
      const Eigen::MatrixXd q = PoseFromBvhMotion(bvh, model, import.meters_per_unit);
      int translating = 0;
      for (int l = 1; l < model.num_links(); ++l) translating += Translates(model.link(l));
      EXPECT_GE(translating, 5);
      for (EulerOrder order : {EulerOrder::kZXY, EulerOrder::kXYZ, EulerOrder::kYZX}) {
        BvhWriteOptions options;
        options.rotation_order = order;
        options.up_axis = up;
        const std::string text = BvhText(model, q, 1.0 / 30, options);
        const BvhFile back = ParseBvh(text, "export.bvh");
        EXPECT_EQ(back.num_channels, 6 + 3 * (model.num_links() - 1) + 3 * translating);
        EXPECT_LT(RoundTripError(model, q, text, options), 1e-6) << ToString(order) << " up " << up;
        // The re-imported model has the same joints translating.
        const Model again = ModelFromBvh(back, import);
        for (int l = 1; l < model.num_links(); ++l) {
          EXPECT_EQ(again.link(l).joint.type, model.link(l).joint.type) << model.link(l).name;
        }
      }
      // --rotation-only: three channels below the root, the translating
      // joints at their offsets, and the warning says how far off that is.
      BvhWriteOptions options;
      options.up_axis = up;
      options.rotation_only = true;
      const std::string text = BvhText(model, q, 1.0 / 30, options);
      EXPECT_EQ(ParseBvh(text, "export.bvh").num_channels, 6 + 3 * (model.num_links() - 1));
      const double error = RoundTripError(model, q, text, options);
      EXPECT_GT(error, 0.01);
      const std::string warning = DroppedTranslations(model, q);
      EXPECT_NE(warning.find("drops the translation of " + std::to_string(translating) +
                             " joints below the root"),
                std::string::npos)
          << warning;
      EXPECT_NE(warning.find("Spine (up to"), std::string::npos) << warning;
    }
  }
  // Constant position channels were folded: nothing to drop, nothing to say.
  const Model folded =
      ModelFromBvh(ParseBvh(test::MakeBvhClip(test::BvhClipLayout::kMotionBuilder, 3), "mb.bvh"));
  EXPECT_EQ(DroppedTranslations(folded, Eigen::MatrixXd::Zero(1, folded.num_dof())), "");
}

TEST(BvhWriterTest, SliderBelowTheRootIsWrittenAsPositionChannels) {
  Model model;
  Link root;
  root.name = "base";
  root.joint.type = JointType::kFree;
  model.AddLink(root);
  Link slide;
  slide.name = "slide";
  slide.parent = 0;
  slide.joint.type = JointType::kSlider;
  slide.joint.axis = Eigen::Vector3d(0.6, 0, 0.8);
  slide.parent_from_joint.translation = Eigen::Vector3d(0.1, 0.2, 0.3);
  model.AddLink(slide);
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(3, model.num_dof());
  q(1, 6) = 0.25;
  q(2, 6) = -0.5;
  q(2, 3) = 1.0;  // the root turned: the slide moves with it
  const BvhWriteOptions options;
  const std::string text = BvhText(model, q, 0.01, options);
  EXPECT_NE(text.find("JOINT slide\n  {\n    OFFSET 10 30 -20\n    CHANNELS 6 Xposition"),
            std::string::npos)
      << text;
  EXPECT_LT(RoundTripError(model, q, text, options), 1e-9);
}

TEST(BvhWriterTest, AxisConversionIsRxMinus90) {
  const Eigen::Matrix3d c = BvhFromWorld("z");
  EXPECT_LT((c * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_LT((c * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LT((c * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_EQ(BvhFromWorld("y"), Eigen::Matrix3d::Identity());
}

TEST(BvhWriterTest, NamesAreMadeUniqueAndSafe) {
  Model model;
  Link root;
  root.name = "my root";
  root.joint.type = JointType::kFree;
  model.AddLink(root);
  Link child;
  child.name = "my_root";
  child.parent = 0;
  child.joint.type = JointType::kBall;
  model.AddLink(child);
  const std::vector<std::string> names = BvhJointNames(model);
  EXPECT_EQ(names[0], "my_root");
  EXPECT_EQ(names[1], "my_root_2");
}

}  // namespace
}  // namespace mc
