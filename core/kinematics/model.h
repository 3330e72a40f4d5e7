#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "core/geometry/rigid3.h"
#include "core/kinematics/coordinate_function.h"

namespace mc {

// Joint types and their coordinates in q (see "Generalized coordinates" below).
enum class JointType { kFree, kBall, kUniversal, kHinge, kSlider, kFixed };

// Number of coordinates of a joint type: free 6, ball 3, universal 2, hinge 1,
// slider 1, fixed 0.
int JointDofCount(JointType type);
const char* ToString(JointType type);  // "free", "ball", ...
bool ParseJointType(const std::string& text, JointType* type);
// The name AddLink gives coordinate k of a joint type ("tx", "rx", "angle",
// ...): DOF names are "<link>.<that>" unless a reader renames them.
const char* DefaultCoordinateName(JointType type, int k);

// A joint axis without a coordinate of its own: it turns (rotation) or moves
// (translation) by function(q) of the joint's coordinate q. OpenSim's
// CustomJoint axes that follow another axis' coordinate (the knee's
// translations as splines of its flexion) become these.
struct CoupledAxis {
  bool rotation = false;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // unit, in the frame it acts in
  CoordinateFunction function;
};

struct Joint {
  JointType type = JointType::kFixed;
  // Hinge and slider: the axis; universal: the first axis. Unit, joint frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  // Universal: the second axis, applied after the first (in the frame the
  // first rotation produced).
  Eigen::Vector3d axis2 = Eigen::Vector3d::UnitX();
  // Hinge and slider only: coupled axes driven by the joint's coordinate,
  // applied in order before its own motion (each in the frame the previous
  // one produced) and after it:
  //   T(q) = A_1(f_1(q)) ... A_m(f_m(q)) * Own(q) * B_1(g_1(q)) ... B_n(g_n(q)).
  // Empty for every joint that is not coupled (and then nothing changes).
  std::vector<CoupledAxis> coupled_before;
  std::vector<CoupledAxis> coupled_after;
  bool coupled() const { return !coupled_before.empty() || !coupled_after.empty(); }
};

// A body segment's shape for occlusion (mc-synth): a capsule between two
// points of the link frame. radius == 0: no shape.
struct Capsule {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d end = Eigen::Vector3d::Zero();
  double radius = 0;
};

struct Link {
  std::string name;
  int parent = -1;  // parent link index; -1: the root, whose parent is the world
  // Where the joint sits in the parent's frame (the BVH OFFSET; a rotation only
  // when the model says so). The link frame is the joint frame after the
  // joint's motion.
  Rigid3d parent_from_joint;
  Joint joint;
  int first_dof = 0;  // index of the joint's first coordinate in q (set by AddLink)
  int num_dof = 0;    // JointDofCount(joint.type)
  Capsule capsule;
};

struct Marker {
  std::string name;
  int link = -1;
  Eigen::Vector3d marker_in_link = Eigen::Vector3d::Zero();
  double weight = 1.0;  // relative weight in IK and labeling
};

// One coordinate of q.
struct Dof {
  std::string name;  // "<link>.<coordinate>", e.g. "hip_l.rx", "knee_l.angle"
  int link = -1;
  bool rotational = true;  // false for translations (free tx ty tz, slider)
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double default_value = 0;
};

// The immutable kinematic tree of a subject: links, joints, limits, markers.
// Built once (AddLink/AddMarker, parents before children), then shared read-only
// by every per-frame workspace (KinematicsData).
//
// Generalized coordinates q (size num_dof(); the pose file stores q per frame):
// the joints' coordinates, link by link in link order:
//   free      [tx ty tz rx ry rz]: translation (m) of the joint in the parent
//             frame, then a rotation vector (rad);  T = Trans(t) * Exp(r)
//   ball      [rx ry rz]: rotation vector;          T = Exp(r)
//   universal [a1 a2] (rad);                        T = Rot(axis, a1) * Rot(axis2, a2)
//   hinge     [angle] (rad);                        T = Rot(axis, angle)
//   slider    [d] (m);                              T = Trans(d * axis)
//   fixed     nothing.
// A hinge or slider with coupled axes (Joint::coupled_before/after) has the
// same one coordinate; its axes' motions follow it through their functions.
// world_from_link = world_from_parent * parent_from_joint * T(q).
//
// Tangent space (velocities, increments, Jacobian columns) has the same size:
// additive for every coordinate except rotation vectors, whose increments are
// local: Exp(r') = Exp(r) * Exp(w). That keeps solvers free of gimbal lock.
class Model {
 public:
  std::string name;

  // Adds a link; its parent must already exist (or be -1 for the root, which
  // must come first). Fills first_dof/num_dof and default DOF records, and
  // returns the link's index. Throws std::invalid_argument for a bad parent or
  // a duplicate name (file readers turn that into an InputError with a line).
  int AddLink(Link link);
  // Adds a marker on an existing link; returns its index.
  int AddMarker(Marker marker);
  // Removes all markers (to attach another marker set).
  void ClearMarkers();

  int num_links() const { return static_cast<int>(links_.size()); }
  int num_dof() const { return static_cast<int>(dofs_.size()); }
  int num_markers() const { return static_cast<int>(markers_.size()); }

  const Link& link(int i) const { return links_[i]; }
  const Marker& marker(int i) const { return markers_[i]; }
  const Dof& dof(int i) const { return dofs_[i]; }
  Dof& mutable_dof(int i) { return dofs_[i]; }
  Link& mutable_link(int i) { return links_[i]; }
  Marker& mutable_marker(int i) { return markers_[i]; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Marker>& markers() const { return markers_; }
  const std::vector<Dof>& dofs() const { return dofs_; }

  int FindLink(const std::string& name) const;    // -1 if absent
  int FindMarker(const std::string& name) const;  // -1 if absent
  const std::vector<int>& Children(int link) const { return children_[link]; }

  // The DOF that move link `link`: its own joint's and every ancestor's,
  // ascending. A marker's Jacobian is zero outside its link's support.
  const std::vector<int>& LinkSupport(int link) const { return support_[link]; }

  Eigen::VectorXd DefaultPose() const;
  Eigen::VectorXd LowerLimits() const;
  Eigen::VectorXd UpperLimits() const;

 private:
  std::vector<Link> links_;
  std::vector<Marker> markers_;
  std::vector<Dof> dofs_;
  std::vector<std::vector<int>> children_;
  std::vector<std::vector<int>> support_;
};

}  // namespace mc
