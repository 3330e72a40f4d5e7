#pragma once

// BVH (Biovision Hierarchy) motion files: reading, and conversion of the
// skeleton to a Model and of the motion to generalized coordinates q.
//
// The BVH convention, as read here (and as Blender and the CMU conversions
// use it): a joint's frame sits at its OFFSET in the parent joint's frame
// (units of the file), rotated by the product of its rotation channels in the
// order they are listed (CHANNELS 3 Zrotation Xrotation Yrotation means
// R = Rz * Rx * Ry), angles in degrees. A joint's position channels give its
// translation in the parent frame and take the OFFSET's place (the OFFSET is
// then only the rest pose). World positions: child = parent position +
// parent rotation * child offset. The world is Y-up.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/model.h"

namespace mc {

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

// "Xposition", ... as BVH writes them.
const char* ToString(BvhChannel channel);
inline bool IsRotation(BvhChannel channel) { return channel >= BvhChannel::kXrotation; }
// 0 = x, 1 = y, 2 = z.
inline int ChannelAxis(BvhChannel channel) { return static_cast<int>(channel) % 3; }

struct BvhJoint {
  std::string name;
  int parent = -1;                                   // index into BvhFile::joints; -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // file units, parent frame
  std::vector<BvhChannel> channels;                  // in file order
  int first_channel = 0;                             // column of channels[0] in BvhFile::motion
  bool end_site = false;                             // an "End Site" block closes this joint
  Eigen::Vector3d end_site_offset = Eigen::Vector3d::Zero();  // file units, this joint's frame
};

struct BvhFile {
  std::vector<BvhJoint> joints;  // depth-first file order: parents before children
  int num_channels = 0;          // sum of the joints' channel counts
  int num_frames = 0;
  double frame_time_s = 0;
  Eigen::MatrixXd motion;  // num_frames x num_channels, as in the file (units, degrees)
};

// Reads a BVH file. Tolerates tabs, CRLF or CR line ends, a missing final
// newline, blank lines, any mix of rotation orders, position channels on any
// joint and roots with 3 channels. Malformed files (unbalanced braces, a
// CHANNELS count that does not match its list, a frame row with too few or too
// many values, a value that is not a number, a Frames count that is not the
// number of rows, no MOTION section, ...) throw InputError with the line.
BvhFile ReadBvhFile(const std::string& path);
BvhFile ParseBvh(const std::string& text, const std::string& source_name);

struct BvhImportOptions {
  // Metres per BVH unit. 0.01 reads centimetre files (most exporters). CMU's
  // cgspeed conversions (cmu_*.bvh) are in their own unit of about 0.056 m
  // (1/0.45 inch = 5.6444 cm): use 0.056444 for them.
  double meters_per_unit = 0.01;
  // The up axis of the model's world: "y" keeps the BVH frame (Y-up); "z"
  // (the toolchain's convention, formats/SPEC.md) puts Rx(+90 deg) on the
  // root's parent_from_joint, so that BVH +Y becomes world +Z and BVH +Z
  // becomes world -Y (as Blender's importer does).
  std::string world_up = "z";
  // Capsule radius as a fraction of the capsule's length.
  double capsule_radius_fraction = 0.15;

  // Throws OptionsError naming the field and the rule it breaks.
  void Validate() const;
  // Validate()'s message, or "" when valid. Deprecated: only until
  // pipeline/subject/subject_template.cc calls Validate(); then remove.
  std::string Check() const;
};

// How the model holds a joint's position channels (BvhTranslationKinds):
//   kNone      no position channel: the OFFSET is the joint's fixed translation.
//   kConstant  position channels whose values never change over the clip (or
//              a clip of no frames): folded into the fixed translation (the
//              OFFSET with each channel's value in its place).
//   kAnimated  position channels that move: the joint gets translation
//              coordinates (a free joint), so the pose reproduces the file.
// The root is a free joint in every case.
enum class BvhTranslationKind { kNone, kConstant, kAnimated };
std::vector<BvhTranslationKind> BvhTranslationKinds(const BvhFile& bvh);
// The joint's fixed translation in the model (file units, parent frame): its
// OFFSET, or for kConstant the channels' constant values in their components.
Eigen::Vector3d BvhRestTranslation(const BvhFile& bvh, int joint);
// What an importer should say once about non-root position channels (empty
// when there are none): which were folded into offsets (and whether they
// differed from the OFFSET), which became translation coordinates.
std::vector<std::string> BvhTranslationNotes(const BvhFile& bvh);

// The skeleton as a Model: the root joint free; every other joint ball (even
// with fewer than three rotation channels), or free when its position channels
// are animated (kAnimated). Links are named after the joints (made unique with
// a "_2", "_3", ... suffix when the file repeats a name). parent_from_joint is
// the scaled BvhRestTranslation (for the root only when it has no position
// channels; with them, the root's whole translation is in q). A non-root free
// joint's translation coordinates are the displacement from that rest
// translation (zero q is the BVH rest pose). A link's capsule runs from its
// origin to its farthest child's offset (or its End Site), radius
// capsule_radius_fraction of that length; no capsule when the length is zero.
// No markers. Throws std::invalid_argument for invalid options.
Model ModelFromBvh(const BvhFile& bvh, const BvhImportOptions& options = {});

// The motion as poses of ModelFromBvh(bvh, options): a num_frames x num_dof
// matrix, one q per row. The root's translation is BvhJointTranslation times
// meters_per_unit when the root has position channels (zero otherwise: its
// OFFSET is then in parent_from_joint); an animated non-root joint's is
// (BvhJointTranslation - OFFSET) times meters_per_unit; every joint's rotation
// vector is Log(product of its rotation channels), unwrapped from frame to
// frame (of the equivalent rotation vectors, the one nearest the previous
// frame's), so that curves do not flip where |r| passes pi.
// Throws std::invalid_argument when `model` does not have bvh's skeleton
// structure (link count, parents, joint types).
Eigen::MatrixXd PoseFromBvhMotion(const BvhFile& bvh, const Model& model, double meters_per_unit);
// The same, with meters_per_unit recovered from the model: the ratio of the
// summed lengths of the model's joint offsets to the BVH's (robust to a model
// whose segment lengths were calibrated since). Throws std::invalid_argument
// when the skeleton has no non-zero offset to measure it by.
Eigen::MatrixXd PoseFromBvhMotion(const BvhFile& bvh, const Model& model);

// One joint in one frame, by the BVH convention above: its rotation in the
// parent frame (the product of its rotation channels, degrees converted to
// radians) and its translation in the parent frame (file units: the OFFSET,
// each component replaced by its position channel where it has one).
Eigen::Matrix3d BvhJointRotation(const BvhFile& bvh, int joint, int frame);
Eigen::Vector3d BvhJointTranslation(const BvhFile& bvh, int joint, int frame);

}  // namespace mc
