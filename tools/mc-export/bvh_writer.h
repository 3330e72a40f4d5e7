#pragma once

// BVH (Biovision Hierarchy) from a model and its poses.
//
// The model's tree becomes the hierarchy, depth first: one ROOT (the model's
// root link) with OFFSET 0 0 0 and six channels (Xposition Yposition
// Zposition, then three rotations), and three rotation channels on every
// other joint whatever its DOF (a hinge or universal joint's rotation is
// written as Euler angles too); a joint below the root that translates (free
// or slider, e.g. a BVH joint with animated position channels that mc-import
// made free) gets six, Xposition Yposition Zposition first: its translation
// in the parent frame (the OFFSET is then the rest pose, zero q), unless
// rotation_only drops them (the joint then sits at its OFFSET; the caller
// warns). A joint's OFFSET is its link's
// parent_from_joint translation; a parent_from_joint rotation is folded into
// the joint's rotation channels, so the file reproduces the model's world
// positions exactly. Every leaf gets an End Site (the far end of its capsule,
// else a tenth of its own offset, else 1 cm up its z axis).
//
// Axes: BVH is Y-up. With up_axis "z" (the toolchain's world, formats/SPEC.md)
// every world vector v is written as C * v with C = bvh_from_world =
// Rx(-90 deg): world +Z becomes BVH +Y, world +Y becomes BVH -Z, world +X
// stays +X (the inverse of what mc-import and Blender do on reading). The
// whole skeleton is turned, not only the root: OFFSETs and End Sites are
// C * offset and each joint's rotation is C * R * C^T, so that all channels
// zero is the model's default pose standing upright in the Y-up world (as
// BVH viewers expect), and world positions are C * (model world positions).
// With up_axis "y" the world is already Y-up and is written as it is
// (C = identity). Lengths are multiplied by units_per_meter.
//
// Angles are degrees, each joint's Euler angles of `rotation_order` (the
// channels' order: ZXY writes "Zrotation Xrotation Yrotation", R = Rz*Rx*Ry),
// unwrapped from frame to frame: of the equivalent angle triples the one
// nearest the previous frame's, so curves never jump by 360 degrees.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/rotation.h"
#include "core/kinematics/model.h"

namespace mc {

struct BvhWriteOptions {
  EulerOrder rotation_order = EulerOrder::kZXY;
  double units_per_meter = 100.0;  // centimetres
  std::string up_axis = "z";       // the model world's up axis: "z" or "y"
  // Three rotation channels on every joint below the root, for consumers that
  // need them: the translations of free and slider joints there are dropped.
  bool rotation_only = false;
};

// Whether the joint can translate (free or slider), and whether BvhText gives
// the link position channels (a translating joint below the root, without
// rotation_only).
bool Translates(const Link& link);
bool WritesPosition(const Model& model, int link, const BvhWriteOptions& options);

// bvh_from_world for a world whose up axis is `up_axis` ("z" or "y"); throws
// std::invalid_argument for anything else.
Eigen::Matrix3d BvhFromWorld(const std::string& up_axis);

// The BVH text ("\n" line ends, no BOM) of the poses `q` (one row per frame,
// model.num_dof() columns, every value finite) at `frame_time_s` seconds per
// frame. Joint names are the link names with white space and braces replaced
// by '_' and made unique with "_2", "_3", ... Throws std::invalid_argument
// for a q of the wrong width.
std::string BvhText(const Model& model, const Eigen::MatrixXd& q, double frame_time_s,
                    const BvhWriteOptions& options);

// What rotation_only loses (empty when nothing): the joints below the root
// whose translation it drops, each with its largest displacement from the
// rest pose in `q` (metres).
std::string DroppedTranslations(const Model& model, const Eigen::MatrixXd& q);

// The joint names BvhText gives the model's links, by link index.
std::vector<std::string> BvhJointNames(const Model& model);

}  // namespace mc
