#include "bench/simbody/model_to_simbody.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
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

// A coupled axis' function (core/kinematics/coordinate_function.h) as the
// SimTK::Function a FunctionBased mobilizer takes, as OpenSim hands its
// SimmSplines to Simbody. `identity`: the joint's own coordinate; `zero`: an
// unused axis.
class AxisFunction : public SimTK::Function {
 public:
  enum class Kind { kIdentity, kZero, kCoupled };
  AxisFunction(Kind kind, const CoordinateFunction* function = nullptr)
      : kind_(kind), function_(function) {}
  SimTK::Real calcValue(const SimTK::Vector& x) const override {
    switch (kind_) {
      case Kind::kIdentity:
        return x[0];
      case Kind::kZero:
        return 0;
      case Kind::kCoupled:
        return function_->Value(x[0]);
    }
    return 0;
  }
  SimTK::Real calcDerivative(const SimTK::Array_<int>& components,
                             const SimTK::Vector& x) const override {
    if (kind_ == Kind::kZero) return 0;
    if (components.size() == 1) return kind_ == Kind::kIdentity ? 1 : function_->Derivative(x[0]);
    if (kind_ == Kind::kIdentity || components.size() > 2) return 0;
    const double h = 1e-6;  // the second derivative (accelerations only)
    return (function_->Derivative(x[0] + h) - function_->Derivative(x[0] - h)) / (2 * h);
  }
  int getArgumentSize() const override { return 1; }
  int getMaxDerivativeOrder() const override { return 2; }

 private:
  Kind kind_;
  const CoordinateFunction* function_;
};

// Completes `axes` (unit, independent) to three independent ones.
void CompleteAxes(std::vector<Eigen::Vector3d>* axes) {
  for (const Eigen::Vector3d& candidate :
       {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()}) {
    if (axes->size() == 3) return;
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < axes->size(); ++i) m.col(i) = (*axes)[i];
    m.col(axes->size()) = candidate;
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(m);
    if (svd.singularValues()[static_cast<int>(axes->size())] > 1e-6) axes->push_back(candidate);
  }
}

// A coupled hinge or slider as a FunctionBased mobilizer (X_FM = translation
// sum_i f_i a_i, then rotations R1 R2 R3 about the axes in turn): the link's
// translations must all come before its rotations (as OpenSim's CustomJoint
// has them), at most three of each.
SimTK::MobilizedBody FunctionBasedBody(SimTK::MobilizedBody& parent, const Link& link,
                                       const SimTK::Body::Rigid& body_info) {
  struct Step {
    bool rotation;
    Eigen::Vector3d axis;
    const CoordinateFunction* function;  // nullptr: the coordinate itself
  };
  std::vector<Step> steps;
  for (const CoupledAxis& c : link.joint.coupled_before)
    steps.push_back({c.rotation, c.axis, &c.function});
  steps.push_back({link.joint.type == JointType::kHinge, link.joint.axis, nullptr});
  for (const CoupledAxis& c : link.joint.coupled_after)
    steps.push_back({c.rotation, c.axis, &c.function});
  std::vector<Eigen::Vector3d> rotation_axes, translation_axes;
  std::vector<const SimTK::Function*> rotations, translations;
  bool rotated = false;
  for (const Step& step : steps) {
    if (!step.rotation && rotated) {
      throw std::invalid_argument("link '" + link.name +
                                  "': a coupled translation after a rotation has no "
                                  "FunctionBased mobilizer here");
    }
    rotated |= step.rotation;
    const SimTK::Function* f = new AxisFunction(
        step.function ? AxisFunction::Kind::kCoupled : AxisFunction::Kind::kIdentity,
        step.function);
    (step.rotation ? rotation_axes : translation_axes).push_back(step.axis);
    (step.rotation ? rotations : translations).push_back(f);
  }
  if (rotations.size() > 3 || translations.size() > 3) {
    throw std::invalid_argument("link '" + link.name +
                                "': more than three coupled rotations or "
                                "translations");
  }
  const size_t used_rotations = rotation_axes.size(), used_translations = translation_axes.size();
  CompleteAxes(&rotation_axes);
  CompleteAxes(&translation_axes);
  if (rotation_axes.size() != 3 || translation_axes.size() != 3) {
    throw std::invalid_argument("link '" + link.name + "': dependent coupled axes");
  }
  for (size_t i = used_rotations; i < 3; ++i)
    rotations.push_back(new AxisFunction(AxisFunction::Kind::kZero));
  for (size_t i = used_translations; i < 3; ++i) {
    translations.push_back(new AxisFunction(AxisFunction::Kind::kZero));
  }
  std::vector<const SimTK::Function*> functions = rotations;
  functions.insert(functions.end(), translations.begin(), translations.end());
  std::vector<SimTK::Vec3> axes;
  for (const Eigen::Vector3d& a : rotation_axes) axes.push_back(ToVec3(a));
  for (const Eigen::Vector3d& a : translation_axes) axes.push_back(ToVec3(a));
  const std::vector<std::vector<int>> indices(6, std::vector<int>{0});
  return SimTK::MobilizedBody::FunctionBased(parent, ToTransform(link.parent_from_joint), body_info,
                                             SimTK::Transform(), 1, functions, indices, axes);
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
    if (link.joint.coupled()) {
      bodies_.push_back(FunctionBasedBody(parent, link, body_info));
      continue;
    }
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
