#include "core/kinematics/kinematics.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace mc {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;

// Exp(w) as a matrix: I + a K + b K^2 with K^2 = w w^T - |w|^2 I, written
// out (the hot path of forward kinematics; ExpSO3 computes the same).
Eigen::Matrix3d RotationMatrixFromRotationVector(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  double a, b;
  if (theta2 < 1e-10) {
    a = 1.0 - theta2 / 6.0;
    b = 0.5 - theta2 / 24.0;
  } else {
    const double theta = std::sqrt(theta2);
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  const double c = 1.0 - b * theta2;
  const double x = w.x(), y = w.y(), z = w.z();
  Eigen::Matrix3d r;
  r << c + b * x * x, b * x * y - a * z, b * x * z + a * y,  //
      b * x * y + a * z, c + b * y * y, b * y * z - a * x,   //
      b * x * z - a * y, b * y * z + a * x, c + b * z * z;
  return r;
}

// The motion of a coupled joint (model.h: coupled axes before and after its
// own) from the frame (rotation, origin), which it moves to the link frame,
// and the twist of a unit increment of its coordinate: a point p of the link
// moves by angular x (p - origin') + linear, origin' the link origin.
// Every axis i contributes f_i'(q) times its own twist (chain rule).
struct CoupledTwist {
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_moment = Eigen::Vector3d::Zero();  // sum of d_i w_i x o_i
};

void ApplyAxis(bool rotation, const Eigen::Vector3d& axis, double value, double derivative,
               Eigen::Matrix3d* frame_rotation, Eigen::Vector3d* frame_origin,
               CoupledTwist* twist) {
  const Eigen::Vector3d axis_out = *frame_rotation * axis;
  if (rotation) {
    if (twist != nullptr) {
      twist->angular += derivative * axis_out;
      twist->angular_moment += derivative * axis_out.cross(*frame_origin);
    }
    *frame_rotation = *frame_rotation * Eigen::AngleAxisd(value, axis).toRotationMatrix();
  } else {
    if (twist != nullptr) twist->linear += derivative * axis_out;
    *frame_origin += value * axis_out;
  }
}

void CoupledJointMotion(const Link& link, double q, Eigen::Matrix3d* frame_rotation,
                        Eigen::Vector3d* frame_origin, CoupledTwist* twist) {
  double value, derivative;
  for (const CoupledAxis& coupled : link.joint.coupled_before) {
    coupled.function.Evaluate(q, &value, &derivative);
    ApplyAxis(coupled.rotation, coupled.axis, value, derivative, frame_rotation, frame_origin,
              twist);
  }
  ApplyAxis(link.joint.type == JointType::kHinge, link.joint.axis, q, 1.0, frame_rotation,
            frame_origin, twist);
  for (const CoupledAxis& coupled : link.joint.coupled_after) {
    coupled.function.Evaluate(q, &value, &derivative);
    ApplyAxis(coupled.rotation, coupled.axis, value, derivative, frame_rotation, frame_origin,
              twist);
  }
  if (twist != nullptr) {
    // sum d_i w_i x (p - o_i) = angular x (p - origin') + angular x origin' - moment
    twist->linear += twist->angular.cross(*frame_origin) - twist->angular_moment;
  }
}

// T(q) of a joint as a rotation matrix and a translation (the joint frame).
void JointMotion(const Link& link, const double* q, Eigen::Matrix3d* rotation,
                 Eigen::Vector3d* translation) {
  if (link.joint.coupled()) {
    rotation->setIdentity();
    translation->setZero();
    CoupledJointMotion(link, q[0], rotation, translation, nullptr);
    return;
  }
  switch (link.joint.type) {
    case JointType::kFree:
      *translation = Eigen::Vector3d(q[0], q[1], q[2]);
      *rotation = RotationMatrixFromRotationVector(Eigen::Vector3d(q[3], q[4], q[5]));
      return;
    case JointType::kBall:
      translation->setZero();
      *rotation = RotationMatrixFromRotationVector(Eigen::Vector3d(q[0], q[1], q[2]));
      return;
    case JointType::kUniversal:
      translation->setZero();
      *rotation = Eigen::AngleAxisd(q[0], link.joint.axis).toRotationMatrix() *
                  Eigen::AngleAxisd(q[1], link.joint.axis2).toRotationMatrix();
      return;
    case JointType::kHinge:
      translation->setZero();
      *rotation = Eigen::AngleAxisd(q[0], link.joint.axis).toRotationMatrix();
      return;
    case JointType::kSlider:
      *translation = q[0] * link.joint.axis;
      rotation->setIdentity();
      return;
    case JointType::kFixed:
      translation->setZero();
      rotation->setIdentity();
      return;
  }
}

// Index of the joint's first rotation-vector coordinate within the link, or -1.
int RotationVectorOffset(JointType type) {
  switch (type) {
    case JointType::kFree:
      return 3;
    case JointType::kBall:
      return 0;
    default:
      return -1;
  }
}

void CheckDataFits(const Model& model, const KinematicsData& data) {
  MC_CHECK(static_cast<int>(data.world_from_link_rotation.size()) == model.num_links() &&
           static_cast<int>(data.dof_axis_in_world.size()) == model.num_dof() &&
           static_cast<int>(data.marker_in_world.size()) == model.num_markers())
      << "KinematicsData was built for another model (links, DOF or markers differ)";
}

void CheckJacobianColumns(const Eigen::Ref<Jacobian3X>& jacobian, int expected) {
  MC_CHECK(jacobian.cols() == expected)
      << "Jacobian has " << jacobian.cols() << " columns, expected " << expected;
}

}  // namespace

KinematicsData::KinematicsData(const Model& model)
    : world_from_link_rotation(model.num_links(), Eigen::Matrix3d::Identity()),
      link_origin_in_world(model.num_links(), Eigen::Vector3d::Zero()),
      dof_axis_in_world(model.num_dof(), Eigen::Vector3d::Zero()),
      dof_point_in_world(model.num_dof(), Eigen::Vector3d::Zero()),
      dof_rotational(model.num_dof(), 0),
      marker_in_world(model.num_markers(), Eigen::Vector3d::Zero()) {
  for (int i = 0; i < model.num_dof(); ++i) dof_rotational[i] = model.dof(i).rotational;
  for (const Link& link : model.links()) {
    if (!link.joint.coupled()) continue;
    if (dof_coupled.empty()) {
      dof_coupled.assign(model.num_dof(), 0);
      dof_linear_in_world.assign(model.num_dof(), Eigen::Vector3d::Zero());
    }
    dof_coupled[link.first_dof] = 1;
  }
  // FK and the Jacobians assume unit axes; a non-unit one is a model-reader bug.
  for (const Link& link : model.links()) {
    const JointType type = link.joint.type;
    if (type == JointType::kHinge || type == JointType::kSlider || type == JointType::kUniversal) {
      MC_CHECK(std::abs(link.joint.axis.norm() - 1) < 1e-9)
          << "link '" << link.name << "': joint axis is not a unit vector";
    }
    if (type == JointType::kUniversal) {
      MC_CHECK(std::abs(link.joint.axis2.norm() - 1) < 1e-9)
          << "link '" << link.name << "': second joint axis is not a unit vector";
    }
  }
}

Eigen::Vector3d KinematicsData::DofMotion(int d, const Eigen::Vector3d& point_in_world) const {
  const Eigen::Vector3d& axis = dof_axis_in_world[d];
  if (!dof_coupled.empty() && dof_coupled[d]) {
    return axis.cross(point_in_world - dof_point_in_world[d]) + dof_linear_in_world[d];
  }
  if (dof_rotational[d]) return axis.cross(point_in_world - dof_point_in_world[d]);
  return axis;
}

Rigid3d JointTransform(const Link& link, const double* q_link) {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  JointMotion(link, q_link, &rotation, &translation);
  return Rigid3d(rotation, translation);
}

namespace {

// Forward kinematics of every link, or of those with mask[l] set.
void ForwardKinematicsOf(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                         const char* mask, KinematicsData* data) {
  MC_CHECK(q.size() == model.num_dof())
      << "q has " << q.size() << " coordinates, the model " << model.num_dof();
  CheckDataFits(model, *data);
  for (int i = 0; i < model.num_links(); ++i) {
    if (mask != nullptr && !mask[i]) continue;
    const Link& link = model.link(i);
    MC_CHECK(mask == nullptr || link.parent < 0 || mask[link.parent])
        << "ForwardKinematics: link '" << link.name << "' is in the set, its parent is not";
    // Most joint frames are only offset (BVH): skip the identity product.
    const Eigen::Quaterniond& parent_from_joint = link.parent_from_joint.rotation;
    const bool rotated = parent_from_joint.vec() != Eigen::Vector3d::Zero();
    Eigen::Matrix3d world_from_joint_rotation;
    Eigen::Vector3d joint_origin_in_world = link.parent_from_joint.translation;
    if (link.parent >= 0) {
      const Eigen::Matrix3d& world_from_parent = data->world_from_link_rotation[link.parent];
      joint_origin_in_world =
          world_from_parent * joint_origin_in_world + data->link_origin_in_world[link.parent];
      world_from_joint_rotation =
          rotated ? Eigen::Matrix3d(world_from_parent * parent_from_joint.toRotationMatrix())
                  : world_from_parent;
    } else {
      world_from_joint_rotation =
          rotated ? parent_from_joint.toRotationMatrix() : Eigen::Matrix3d::Identity();
    }
    Eigen::Matrix3d& world_from_link = data->world_from_link_rotation[i];
    Eigen::Vector3d& link_origin = data->link_origin_in_world[i];
    if (link.joint.coupled()) {
      world_from_link = world_from_joint_rotation;
      link_origin = joint_origin_in_world;
      CoupledTwist twist;
      CoupledJointMotion(link, q[link.first_dof], &world_from_link, &link_origin, &twist);
      data->dof_axis_in_world[link.first_dof] = twist.angular;
      data->dof_point_in_world[link.first_dof] = link_origin;
      data->dof_linear_in_world[link.first_dof] = twist.linear;
      continue;
    }
    Eigen::Matrix3d joint_rotation;
    Eigen::Vector3d joint_translation;
    JointMotion(link, q.data() + link.first_dof, &joint_rotation, &joint_translation);
    world_from_link = world_from_joint_rotation * joint_rotation;
    link_origin = joint_origin_in_world + world_from_joint_rotation * joint_translation;

    // Every rotation of a joint turns about the link origin; local rotation
    // vector increments turn about the link's own axes.
    const int d = link.first_dof;
    switch (link.joint.type) {
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) {
          data->dof_axis_in_world[d + k] = world_from_joint_rotation.col(k);
          data->dof_point_in_world[d + k] = link_origin;
          data->dof_axis_in_world[d + 3 + k] = world_from_link.col(k);
          data->dof_point_in_world[d + 3 + k] = link_origin;
        }
        break;
      case JointType::kBall:
        for (int k = 0; k < 3; ++k) {
          data->dof_axis_in_world[d + k] = world_from_link.col(k);
          data->dof_point_in_world[d + k] = link_origin;
        }
        break;
      case JointType::kUniversal:
        // The second axis is fixed in the frame after the first rotation, and
        // the second rotation leaves it unchanged, so world_from_link maps it.
        data->dof_axis_in_world[d] = world_from_joint_rotation * link.joint.axis;
        data->dof_axis_in_world[d + 1] = world_from_link * link.joint.axis2;
        data->dof_point_in_world[d] = link_origin;
        data->dof_point_in_world[d + 1] = link_origin;
        break;
      case JointType::kHinge:
      case JointType::kSlider:
        data->dof_axis_in_world[d] = world_from_joint_rotation * link.joint.axis;
        data->dof_point_in_world[d] = link_origin;
        break;
      case JointType::kFixed:
        break;
    }
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    const Marker& marker = model.marker(m);
    if (mask != nullptr && !mask[marker.link]) continue;
    data->marker_in_world[m] = data->world_from_link_rotation[marker.link] * marker.marker_in_link +
                               data->link_origin_in_world[marker.link];
  }
}

}  // namespace

void ForwardKinematics(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                       KinematicsData* data) {
  ForwardKinematicsOf(model, q, nullptr, data);
}

void ForwardKinematics(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const std::vector<char>& links, KinematicsData* data) {
  MC_CHECK(static_cast<int>(links.size()) == model.num_links())
      << "ForwardKinematics: the link set has " << links.size() << " entries, the model "
      << model.num_links() << " links";
  ForwardKinematicsOf(model, q, links.data(), data);
}

namespace {

// Of the rotation vectors equivalent to `principal` (norm in [0, pi]), the one
// nearest reference.
Eigen::Vector3d EquivalentNear(const Eigen::Vector3d& principal, const Eigen::Vector3d& reference) {
  const double angle = principal.norm();
  Eigen::Vector3d direction;
  if (angle > 1e-12) {
    direction = principal / angle;
  } else {
    // The identity: its other rotation vectors lie on spheres of radius 2 pi k,
    // the nearest one along the reference.
    const double reference_norm = reference.norm();
    if (reference_norm < kTwoPi / 2) return principal;
    direction = reference / reference_norm;
  }
  // All rotation vectors of the rotation: direction * (angle + 2 pi k).
  const double k = std::round((reference.dot(direction) - angle) / kTwoPi);
  if (k == 0) return principal;
  return direction * (angle + kTwoPi * k);
}

}  // namespace

Eigen::Vector3d RotationVectorNear(const Eigen::Matrix3d& rotation,
                                   const Eigen::Vector3d& reference) {
  return EquivalentNear(LogSO3(rotation), reference);
}

Eigen::Vector3d RotationVectorNear(const Eigen::Quaterniond& rotation,
                                   const Eigen::Vector3d& reference) {
  return EquivalentNear(RotationVectorFromQuaternion(rotation), reference);
}

Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  double c, s;  // cos(theta / 2), sin(theta / 2) / theta
  if (theta2 < 1e-10) {
    c = 1.0 - theta2 / 8.0;
    s = 0.5 - theta2 / 48.0;
  } else {
    const double theta = std::sqrt(theta2);
    c = std::cos(0.5 * theta);
    s = std::sin(0.5 * theta) / theta;
  }
  return Eigen::Quaterniond(c, s * w.x(), s * w.y(), s * w.z());
}

Eigen::Vector3d RotationVectorFromQuaternion(const Eigen::Quaterniond& rotation) {
  // q and -q are the same rotation; w >= 0 gives the angle in [0, pi].
  const double sign = rotation.w() < 0 ? -1.0 : 1.0;
  const Eigen::Vector3d v = sign * rotation.vec();
  const double w = sign * rotation.w();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v / std::max(w, 1e-300);  // theta ~ 2 s
  return v * (2.0 * std::atan2(s, w) / s);
}

Eigen::VectorXd Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                          const Eigen::Ref<const Eigen::VectorXd>& v) {
  Eigen::VectorXd out(model.num_dof());
  Integrate(model, q, v, out);
  return out;
}

void Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> q_out) {
  MC_CHECK(q.size() == model.num_dof() && v.size() == model.num_dof() &&
           q_out.size() == model.num_dof())
      << "Integrate: q, v and q_out must have num_dof = " << model.num_dof() << " entries";
  for (const Link& link : model.links()) {
    const int rotation_offset = RotationVectorOffset(link.joint.type);
    for (int k = 0; k < link.num_dof; ++k) {
      if (rotation_offset >= 0 && k >= rotation_offset) continue;
      const int i = link.first_dof + k;
      q_out[i] = q[i] + v[i];
    }
    if (rotation_offset >= 0) {
      const int i = link.first_dof + rotation_offset;
      const Eigen::Vector3d r = q.segment<3>(i);
      const Eigen::Vector3d w = v.segment<3>(i);
      q_out.segment<3>(i) =
          RotationVectorNear(QuaternionFromRotationVector(r) * QuaternionFromRotationVector(w), r);
    }
  }
}

Eigen::VectorXd Difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                           const Eigen::Ref<const Eigen::VectorXd>& q1) {
  Eigen::VectorXd out(model.num_dof());
  Difference(model, q0, q1, out);
  return out;
}

void Difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                const Eigen::Ref<const Eigen::VectorXd>& q1, Eigen::Ref<Eigen::VectorXd> v) {
  MC_CHECK(q0.size() == model.num_dof() && q1.size() == model.num_dof() &&
           v.size() == model.num_dof())
      << "Difference: q0, q1 and v must have num_dof = " << model.num_dof() << " entries";
  for (const Link& link : model.links()) {
    const int rotation_offset = RotationVectorOffset(link.joint.type);
    for (int k = 0; k < link.num_dof; ++k) {
      if (rotation_offset >= 0 && k >= rotation_offset) continue;
      const int i = link.first_dof + k;
      v[i] = q1[i] - q0[i];
    }
    if (rotation_offset >= 0) {
      const int i = link.first_dof + rotation_offset;
      const Eigen::Quaterniond r0 = QuaternionFromRotationVector(q0.segment<3>(i));
      const Eigen::Quaterniond r1 = QuaternionFromRotationVector(q1.segment<3>(i));
      v.segment<3>(i) = RotationVectorFromQuaternion(r0.conjugate() * r1);
    }
  }
}

void PointJacobianCompact(const Model& model, const KinematicsData& data, int link,
                          const Eigen::Vector3d& point_in_world, Eigen::Ref<Jacobian3X> jacobian) {
  const std::vector<int>& support = model.LinkSupport(link);
  CheckJacobianColumns(jacobian, static_cast<int>(support.size()));
  if (!data.dof_coupled.empty()) {
    for (size_t a = 0; a < support.size(); ++a)
      jacobian.col(a) = data.DofMotion(support[a], point_in_world);
    return;
  }
  for (size_t a = 0; a < support.size(); ++a) {
    const int d = support[a];
    const Eigen::Vector3d& axis = data.dof_axis_in_world[d];
    if (data.dof_rotational[d]) {
      jacobian.col(a) = axis.cross(point_in_world - data.dof_point_in_world[d]);
    } else {
      jacobian.col(a) = axis;
    }
  }
}

void MarkerJacobianCompact(const Model& model, const KinematicsData& data, int marker,
                           Eigen::Ref<Jacobian3X> jacobian) {
  PointJacobianCompact(model, data, model.marker(marker).link, data.marker_in_world[marker],
                       jacobian);
}

void LinkOriginJacobianCompact(const Model& model, const KinematicsData& data, int link,
                               Eigen::Ref<Jacobian3X> jacobian) {
  PointJacobianCompact(model, data, link, data.link_origin_in_world[link], jacobian);
}

namespace {

// Scatters the compact Jacobian of a point on `link` into the full form.
void FullPointJacobian(const Model& model, const KinematicsData& data, int link,
                       const Eigen::Vector3d& point_in_world, Eigen::Ref<Jacobian3X> jacobian) {
  CheckJacobianColumns(jacobian, model.num_dof());
  jacobian.setZero();
  const std::vector<int>& support = model.LinkSupport(link);
  if (!data.dof_coupled.empty()) {
    for (const int d : support) jacobian.col(d) = data.DofMotion(d, point_in_world);
    return;
  }
  for (const int d : support) {
    const Eigen::Vector3d& axis = data.dof_axis_in_world[d];
    if (data.dof_rotational[d]) {
      jacobian.col(d) = axis.cross(point_in_world - data.dof_point_in_world[d]);
    } else {
      jacobian.col(d) = axis;
    }
  }
}

}  // namespace

void MarkerJacobian(const Model& model, const KinematicsData& data, int marker,
                    Eigen::Ref<Jacobian3X> jacobian) {
  FullPointJacobian(model, data, model.marker(marker).link, data.marker_in_world[marker], jacobian);
}

void LinkOriginJacobian(const Model& model, const KinematicsData& data, int link,
                        Eigen::Ref<Jacobian3X> jacobian) {
  FullPointJacobian(model, data, link, data.link_origin_in_world[link], jacobian);
}

Eigen::Matrix3d LinkLocalRotation(const Model& model, int link,
                                  const Eigen::Ref<const Eigen::VectorXd>& q) {
  MC_CHECK(q.size() == model.num_dof()) << "q has " << q.size() << " coordinates";
  const Link& l = model.link(link);
  Eigen::Matrix3d joint_rotation;
  Eigen::Vector3d joint_translation;
  JointMotion(l, q.data() + l.first_dof, &joint_rotation, &joint_translation);
  return l.parent_from_joint.rotation.toRotationMatrix() * joint_rotation;
}

Eigen::Vector3d LinkLocalEulerNear(const Model& model, int link,
                                   const Eigen::Ref<const Eigen::VectorXd>& q, EulerOrder order,
                                   const Eigen::Vector3d& previous) {
  return MatrixToEulerNear(LinkLocalRotation(model, link, q), order, previous);
}

void SetLinkLocalRotation(const Model& model, int link,
                          const Eigen::Matrix3d& parent_from_link_rotation, Eigen::VectorXd* q) {
  MC_CHECK(q->size() == model.num_dof()) << "q has " << q->size() << " coordinates";
  const Link& l = model.link(link);
  const int offset = RotationVectorOffset(l.joint.type);
  MC_CHECK(offset >= 0) << "SetLinkLocalRotation: link '" << l.name << "' has a "
                        << ToString(l.joint.type) << " joint, not a ball or free one";
  const Eigen::Matrix3d joint_rotation =
      l.parent_from_joint.rotation.toRotationMatrix().transpose() * parent_from_link_rotation;
  const int i = l.first_dof + offset;
  q->segment<3>(i) = RotationVectorNear(joint_rotation, q->segment<3>(i));
}

int ClampToLimits(const Model& model, Eigen::VectorXd* q) {
  MC_CHECK(q->size() == model.num_dof()) << "q has " << q->size() << " coordinates";
  int moved = 0;
  for (int i = 0; i < model.num_dof(); ++i) {
    const Dof& dof = model.dof(i);
    double& value = (*q)[i];
    if (value < dof.lower) {
      value = dof.lower;
      ++moved;
    } else if (value > dof.upper) {
      value = dof.upper;
      ++moved;
    }
  }
  return moved;
}

}  // namespace mc
