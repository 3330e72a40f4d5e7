#include "bench/simbody/model_to_simbody.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/kinematics/kinematics.h"

namespace mc {
namespace {

SimTK::Vec3 ToVec3(const Eigen::Vector3d& v) { return SimTK::Vec3(v.x(), v.y(), v.z()); }

SimTK::Rotation ToRotation(const Eigen::Quaterniond& q) {
  return SimTK::Rotation(SimTK::Quaternion(q.w(), q.x(), q.y(), q.z()));
}

SimTK::Transform ToTransform(const Rigid3d& x) {
  return SimTK::Transform(ToRotation(x.rotation), ToVec3(x.translation));
}

// A: Simbody's mobilizer axes onto ours (see the header).
Eigen::Quaterniond AxisFrame(const Link& link) {
  const Joint& joint = link.joint;
  switch (joint.type) {
    case JointType::kHinge:
      return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), joint.axis);
    case JointType::kSlider:
      return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), joint.axis);
    case JointType::kUniversal: {
      const Eigen::Vector3d x = joint.axis.normalized(), y = joint.axis2.normalized();
      if (std::abs(x.dot(y)) > 1e-9) {
        throw std::invalid_argument("link '" + link.name +
                                    "': a universal joint with axes that are not perpendicular "
                                    "has no Simbody mobilizer");
      }
      Eigen::Matrix3d a;
      a << x, y, x.cross(y);
      return Eigen::Quaterniond(a);
    }
    default:
      return Eigen::Quaterniond::Identity();
  }
}

}  // namespace

SimbodyModel::SimbodyModel(const Model& model) : model_(model), matter_(system_) {
  // The Assembler needs no mass; Simbody wants a valid body all the same.
  const SimTK::Body::Rigid body_info(
      SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::UnitInertia(1.0)));
  bodies_.reserve(model.num_links());
  for (int l = 0; l < model.num_links(); ++l) {
    const Link& link = model.link(l);
    SimTK::MobilizedBody& parent = link.parent < 0 ? matter_.updGround() : bodies_[link.parent];
    const Eigen::Quaterniond a = AxisFrame(link);
    const SimTK::Transform x_pf = ToTransform(
        Rigid3d(link.parent_from_joint.rotation * a, link.parent_from_joint.translation));
    const SimTK::Transform x_bm(ToRotation(a), SimTK::Vec3(0));
    switch (link.joint.type) {
      case JointType::kFree:
        bodies_.push_back(SimTK::MobilizedBody::Free(parent, x_pf, body_info, x_bm));
        break;
      case JointType::kBall:
        bodies_.push_back(SimTK::MobilizedBody::Ball(parent, x_pf, body_info, x_bm));
        break;
      case JointType::kUniversal:
        bodies_.push_back(SimTK::MobilizedBody::Universal(parent, x_pf, body_info, x_bm));
        break;
      case JointType::kHinge:
        bodies_.push_back(SimTK::MobilizedBody::Pin(parent, x_pf, body_info, x_bm));
        break;
      case JointType::kSlider:
        bodies_.push_back(SimTK::MobilizedBody::Slider(parent, x_pf, body_info, x_bm));
        break;
      case JointType::kFixed:
        bodies_.push_back(SimTK::MobilizedBody::Weld(parent, x_pf, body_info, x_bm));
        break;
    }
  }
  system_.realizeTopology();
}

void SimbodyModel::SetPose(const Eigen::VectorXd& q, SimTK::State* state) const {
  for (int l = 0; l < model_.num_links(); ++l) {
    const Link& link = model_.link(l);
    const double* q_link = q.data() + link.first_dof;
    const SimTK::MobilizedBody& body = bodies_[l];
    switch (link.joint.type) {
      case JointType::kFree: {
        const Eigen::Quaterniond r =
            QuaternionFromRotationVector(Eigen::Vector3d(q_link[3], q_link[4], q_link[5]));
        body.setQToFitTransform(
            *state, SimTK::Transform(ToRotation(r), SimTK::Vec3(q_link[0], q_link[1], q_link[2])));
        break;
      }
      case JointType::kBall:
        body.setQToFitRotation(*state, ToRotation(QuaternionFromRotationVector(
                                           Eigen::Vector3d(q_link[0], q_link[1], q_link[2]))));
        break;
      case JointType::kUniversal:
        body.setOneQ(*state, 0, q_link[0]);
        body.setOneQ(*state, 1, q_link[1]);
        break;
      case JointType::kHinge:
      case JointType::kSlider:
        body.setOneQ(*state, 0, q_link[0]);
        break;
      case JointType::kFixed:
        break;
    }
  }
}

Eigen::VectorXd SimbodyModel::Pose(const SimTK::State& state,
                                   const Eigen::VectorXd& reference) const {
  Eigen::VectorXd q = reference;
  for (int l = 0; l < model_.num_links(); ++l) {
    const Link& link = model_.link(l);
    double* q_link = q.data() + link.first_dof;
    const SimTK::MobilizedBody& body = bodies_[l];
    switch (link.joint.type) {
      case JointType::kFree:
      case JointType::kBall: {
        // X_BM = identity for these: X_FM is our T(q).
        const SimTK::Transform& x_fm = body.getMobilizerTransform(state);
        const SimTK::Quaternion r = x_fm.R().convertRotationToQuaternion();
        const int at = link.joint.type == JointType::kFree ? 3 : 0;
        const Eigen::Vector3d v =
            RotationVectorNear(Eigen::Quaterniond(r[0], r[1], r[2], r[3]),
                               Eigen::Vector3d(q_link[at], q_link[at + 1], q_link[at + 2]));
        for (int k = 0; k < 3; ++k) q_link[at + k] = v[k];
        if (at == 3) {
          for (int k = 0; k < 3; ++k) q_link[k] = x_fm.p()[k];
        }
        break;
      }
      case JointType::kUniversal:
        q_link[0] = body.getOneQ(state, 0);
        q_link[1] = body.getOneQ(state, 1);
        break;
      case JointType::kHinge:
      case JointType::kSlider:
        q_link[0] = body.getOneQ(state, 0);
        break;
      case JointType::kFixed:
        break;
    }
  }
  return q;
}

Eigen::Vector3d SimbodyModel::MarkerInWorld(const SimTK::State& state, int marker) const {
  const Marker& m = model_.marker(marker);
  const SimTK::Vec3 p =
      bodies_[m.link].findStationLocationInGround(state, ToVec3(m.marker_in_link));
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

void SimbodyModel::AddMarkers(SimTK::Markers* markers) const {
  for (int m = 0; m < model_.num_markers(); ++m) {
    const Marker& marker = model_.marker(m);
    markers->addMarker(marker.name, bodies_[marker.link].getMobilizedBodyIndex(),
                       ToVec3(marker.marker_in_link), marker.weight);
  }
}

double MaxMarkerDifference(const Model& model, SimbodyModel* simbody,
                           const std::vector<Eigen::VectorXd>& poses) {
  KinematicsData data(model);
  SimTK::State state = simbody->system().getDefaultState();
  double worst = 0;
  for (const Eigen::VectorXd& q : poses) {
    ForwardKinematics(model, q, &data);
    simbody->SetPose(q, &state);
    simbody->system().realize(state, SimTK::Stage::Position);
    for (int m = 0; m < model.num_markers(); ++m) {
      worst = std::max(worst, (simbody->MarkerInWorld(state, m) - data.marker_in_world[m]).norm());
    }
  }
  return worst;
}

}  // namespace mc
