#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "core/kinematics/model.h"

namespace mc {

// Built-in motions for subject models without recorded motion, so that the
// virtual studio works on a fresh clone.
enum class MotionKind {
  kWalk,   // walking on a circle around the volume centre
  kTurn,   // stepping on the spot while turning a full circle
  kArms,   // standing, arms raised and swung
  kSquat,  // standing, squatting
  kMix,    // the four above in turn, blended smoothly (the default)
};
bool ParseMotionKind(const std::string& text, MotionKind* kind);

struct ProceduralMotionOptions {
  MotionKind kind = MotionKind::kMix;
  double duration_s = 10.0;
  double frame_rate_hz = 30.0;
  // The walking circle's centre on the floor (world, z up) and radius.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double path_radius_m = 0.6;
  double walking_speed_mps = 1.0;
  // Every DOF the named motions do not drive (fingers, extra spine segments,
  // any joint of an unknown skeleton) gets a slow sinusoid of this amplitude
  // with seeded frequency and phase, so that every DOF moves.
  double generic_amplitude_rad = 0.14;
  uint64_t seed = 1;
};

// The motion as a T x num_dof matrix of generalized coordinates (rows are
// frames). Joints are driven by their link names (pelvis, spine, chest, neck,
// head, clavicle_l, shoulder_l, elbow_l, wrist_l, hip_l, knee_l, ankle_l,
// toes_l and the _r twins; see models/README.md), anatomically: a flexion,
// abduction and twist per joint, projected on the joint's axes, so the same
// motion drives any model of the family and ignores joints it lacks. Values
// are kept within the joint limits. The root must be a free joint.
Eigen::MatrixXd ProceduralMotion(const Model& model, const ProceduralMotionOptions& options);

// Resamples a motion (rows = frames at rate_in_hz) to rate_out_hz by geodesic
// interpolation in the model's coordinates (rotation vectors through SO(3)).
Eigen::MatrixXd ResampleMotion(const Model& model, const Eigen::MatrixXd& motion, double rate_in_hz,
                               double rate_out_hz);

}  // namespace mc
