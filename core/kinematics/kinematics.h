#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/geometry/rigid3.h"
#include "core/geometry/rotation.h"
#include "core/kinematics/model.h"

namespace mc {

// The per-frame workspace of forward kinematics (Pinocchio's Data): sized once
// from a Model, then filled by ForwardKinematics without allocating. One per
// thread; rebuild it when the model's structure changes (links, DOF, markers).
struct KinematicsData {
  explicit KinematicsData(const Model& model);

  // world_from_link, per link: x_in_world = rotation * x_in_link + origin.
  std::vector<Eigen::Matrix3d> world_from_link_rotation;
  std::vector<Eigen::Vector3d> link_origin_in_world;

  // Per DOF, the motion of a unit tangent increment (see model.h): a rotational
  // DOF turns about dof_axis_in_world through dof_point_in_world; a
  // translational one moves along dof_axis_in_world (the point is unused).
  std::vector<Eigen::Vector3d> dof_axis_in_world;
  std::vector<Eigen::Vector3d> dof_point_in_world;
  // Copied from the model's Dof records so that Jacobian loops stay in cache.
  std::vector<char> dof_rotational;
  // Models with coupled joints (model.h) only, else empty: per DOF, 1 when its
  // motion is the general twist dof_axis_in_world x (p - dof_point_in_world)
  // + dof_linear_in_world (a coupled joint's coordinate; the axis is then the
  // total angular velocity, not a unit vector, and may be zero).
  std::vector<char> dof_coupled;
  std::vector<Eigen::Vector3d> dof_linear_in_world;

  // The velocity of the world point `point_in_world` (on a link DOF d moves)
  // for a unit increment of DOF d: one Jacobian column.
  Eigen::Vector3d DofMotion(int d, const Eigen::Vector3d& point_in_world) const;

  std::vector<Eigen::Vector3d> marker_in_world;
};

// Jacobians with 3 rows (a point in the world) and one column per tangent DOF.
using Jacobian3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// Measured marker positions in the world, one row (x y z, m) per model marker,
// NaN rows for missing markers. Row-major, as files and
// std::vector<Eigen::Vector3d> store them (Eigen::Map either without a copy);
// functions taking an Eigen::Ref of it copy a column-major matrix.
using MarkerPositions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// The joint's motion T(q) for the link's coordinates q_link[0 .. num_dof).
Rigid3d JointTransform(const Link& link, const double* q_link);

// Link poses, DOF axes and marker positions in the world for the pose q.
void ForwardKinematics(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                       KinematicsData* data);
// The same for the links with links[l] != 0 only (and their DOF and markers);
// every such link's parent must be in the set too. The rest of data keeps
// what it held. Solvers skip the links no marker depends on with it.
void ForwardKinematics(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const std::vector<char>& links, KinematicsData* data);

// q' = q (+) v: translations and joint angles add; a rotation vector r moves to
// r' with Exp(r') = Exp(r) * Exp(w) (local increment w). Of the rotation
// vectors of that rotation, r' is the one nearest r, so rotation-vector curves
// stay continuous through |r| = pi (a root turning on the spot keeps counting).
Eigen::VectorXd Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                          const Eigen::Ref<const Eigen::VectorXd>& v);
// The same into q_out (sized num_dof); q_out may alias q or v.
void Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> q_out);

// v = q1 (-) q0, the inverse of Integrate: Exp(r1) = Exp(r0) * Exp(w) with
// |w| <= pi. Integrate(q0, Difference(q0, q1)) reproduces q1's rotations
// exactly, and q1's rotation vectors too when they are the ones nearest q0's
// (always so when every |r| < pi / 2).
Eigen::VectorXd Difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                           const Eigen::Ref<const Eigen::VectorXd>& q1);
// The same into v (sized num_dof); v may alias q0 or q1.
void Difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                const Eigen::Ref<const Eigen::VectorXd>& q1, Eigen::Ref<Eigen::VectorXd> v);

// Of the rotation vectors r with Exp(r) == rotation, the one nearest reference.
Eigen::Vector3d RotationVectorNear(const Eigen::Matrix3d& rotation,
                                   const Eigen::Vector3d& reference);
Eigen::Vector3d RotationVectorNear(const Eigen::Quaterniond& rotation,
                                   const Eigen::Vector3d& reference);

// Rotation vectors and unit quaternions, without the detour through matrices
// (ExpSO3 / LogSO3 give the same): the unit quaternion of Exp(r), and the
// rotation vector (norm in [0, pi]) of a unit quaternion.
Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& rotation_vector);
Eigen::Vector3d RotationVectorFromQuaternion(const Eigen::Quaterniond& rotation);

// d point_in_world / d v for a point fixed to `link`, at the pose of `data`,
// in compact form: J has LinkSupport(link).size() columns, column a for DOF
// LinkSupport(link)[a]. Every other column of the full Jacobian is zero.
void PointJacobianCompact(const Model& model, const KinematicsData& data, int link,
                          const Eigen::Vector3d& point_in_world, Eigen::Ref<Jacobian3X> jacobian);

// d marker_in_world / d v: 3 x num_dof, zero outside the marker link's support.
void MarkerJacobian(const Model& model, const KinematicsData& data, int marker,
                    Eigen::Ref<Jacobian3X> jacobian);
// Compact form: 3 x LinkSupport(link).size(), the support columns in order.
void MarkerJacobianCompact(const Model& model, const KinematicsData& data, int marker,
                           Eigen::Ref<Jacobian3X> jacobian);

// d link_origin_in_world / d v, full (3 x num_dof) and compact.
void LinkOriginJacobian(const Model& model, const KinematicsData& data, int link,
                        Eigen::Ref<Jacobian3X> jacobian);
void LinkOriginJacobianCompact(const Model& model, const KinematicsData& data, int link,
                               Eigen::Ref<Jacobian3X> jacobian);

// The link's rotation in its parent's frame (for export):
// parent_from_joint.rotation * T(q).rotation.
Eigen::Matrix3d LinkLocalRotation(const Model& model, int link,
                                  const Eigen::Ref<const Eigen::VectorXd>& q);
// The same as Euler angles of `order` (BVH channels), the solution nearest
// `previous` so that exported angle curves do not jump by 2 pi.
Eigen::Vector3d LinkLocalEulerNear(const Model& model, int link,
                                   const Eigen::Ref<const Eigen::VectorXd>& q, EulerOrder order,
                                   const Eigen::Vector3d& previous);
// The inverse for a ball or free joint: sets the link's rotation vector in *q
// so that LinkLocalRotation(model, link, *q) == parent_from_link_rotation,
// choosing the rotation vector nearest the one *q holds (pass the previous
// frame's q to keep curves continuous). Other coordinates stay unchanged.
void SetLinkLocalRotation(const Model& model, int link,
                          const Eigen::Matrix3d& parent_from_link_rotation, Eigen::VectorXd* q);

// Clamps every coordinate into [lower, upper]; returns how many it moved.
int ClampToLimits(const Model& model, Eigen::VectorXd* q);

}  // namespace mc
