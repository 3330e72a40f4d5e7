#pragma once

// Our kinematic Model (core/kinematics/model.h) as a Simbody MultibodySystem,
// for the peer benchmark against Simbody's Assembler (the engine under
// OpenSim's inverse kinematics).
//
// Debian's libsimbody-dev is built without NDEBUG, and class layouts depend on
// it: every file including Simbody headers must be compiled without NDEBUG
// (bench/simbody/CMakeLists.txt undefines it; this check catches a build that
// does not).
#ifdef NDEBUG
#error "Simbody headers need NDEBUG undefined here (Debian's libsimbody is built without it)"
#endif

#include <Simbody.h>

#include <Eigen/Core>
#include <vector>

#include "core/kinematics/model.h"

namespace mc {

// Joint by joint, with body frame = our link frame:
//   free      -> MobilizedBody::Free   (quaternion + translation of M in F)
//   ball      -> MobilizedBody::Ball   (quaternion)
//   universal -> MobilizedBody::Universal (x, then the new y)
//   hinge     -> MobilizedBody::Pin    (about z)
//   slider    -> MobilizedBody::Slider (along x)
//   fixed     -> MobilizedBody::Weld
//   hinge or slider with coupled axes -> MobilizedBody::FunctionBased (the
//             mobilizer OpenSim builds for a CustomJoint), the coupled
//             functions wrapped as SimTK::Function
// Simbody's mobilizers move along fixed axes of their F and M frames, ours
// along the joint's axes: F = parent_from_joint * A and M = A, with A the
// rotation taking Simbody's axes onto ours (z -> hinge axis, x -> slider axis,
// x, y -> universal axis, axis2), so that X_PB = parent_from_joint * T(q).
// Joint limits are not carried over (the Assembler would need them as
// restrictQ on quaternions, which it cannot express for ball joints).
class SimbodyModel {
 public:
  // Throws std::invalid_argument for a universal joint whose axes are not
  // perpendicular (no Simbody mobilizer matches it).
  explicit SimbodyModel(const Model& model);

  SimTK::MultibodySystem& system() { return system_; }
  const SimTK::SimbodyMatterSubsystem& matter() const { return matter_; }
  const SimTK::MobilizedBody& body(int link) const { return bodies_[link]; }

  // Sets state's q to our generalized coordinates q (state realized to
  // Topology at least).
  void SetPose(const Eigen::VectorXd& q, SimTK::State* state) const;
  // The inverse: our q at state (realized to Position); rotation vectors the
  // ones nearest `reference`'s.
  Eigen::VectorXd Pose(const SimTK::State& state, const Eigen::VectorXd& reference) const;
  // The model's marker `marker` in the world at state (realized to Position).
  Eigen::Vector3d MarkerInWorld(const SimTK::State& state, int marker) const;
  // Adds every model marker (with its weight) to `markers`, in model order,
  // so that Markers::MarkerIx(m) is model marker m.
  void AddMarkers(SimTK::Markers* markers) const;

 private:
  const Model& model_;
  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  std::vector<SimTK::MobilizedBody> bodies_;  // per link
};

// The largest distance (m) between our forward kinematics and Simbody's over
// the markers of `poses` (one column each).
double MaxMarkerDifference(const Model& model, SimbodyModel* simbody,
                           const std::vector<Eigen::VectorXd>& poses);

}  // namespace mc
