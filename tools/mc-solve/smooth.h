#pragma once

// mc-solve --smooth: a batch refinement of the per-frame poses over windows of
// frames with Ceres, trading marker fit against smooth joint motion.
//
// Cost of a window, in m^2 like the per-frame IK (core/kinematics/marker_ik.h):
//   sum over frames t, present markers m   w_m |marker_m(q_t) - target_m,t|^2
//   + sum over interior frames t, DOF i    (marker_noise_m / sigma_i)^2 |a_i,t|^2
//   + sum over frames t, DOF i             anchor_weight |q_t (-) q0_t|_i^2
// a_t is the second difference of the pose (an acceleration: rad/s^2 or
// m/s^2), sigma_i the expected acceleration of that DOF (rotation_accel or
// translation_accel): a Gaussian motion model, so that the minimum is the
// most probable trajectory for markers with that noise (MAP). Rotation
// vectors take their acceleration as the change of the local angular step,
// Log(R_t^-1 R_t+1) / h - Log(R_t-1^-1 R_t) / h', not as coordinate
// differences. q0_t is the per-frame solution; the anchor only keeps DOF that
// no marker sees in the whole window well posed (fingers of a 40-marker set).
//
// Unknowns: per frame and per joint, the increment from q0_t: local
// (Exp(r) = Exp(r0) Exp(d)) for unlimited rotation vectors, additive for every
// other coordinate, so that joint limits are bounds on the unknowns. One
// parameter block per (frame, joint): a marker's residual depends only on the
// joints of its link's support (ancestors), and its Jacobian blocks come from
// core/kinematics' compact marker Jacobian, so the normal equations keep the
// tree's sparsity (Ceres' sparse Cholesky). Forward kinematics runs once per
// frame and evaluation (a Ceres EvaluationCallback), not once per marker.
//
// Windows: runs of frames with a usable pose (finite q) are cut into cores of
// window_frames; each is solved with overlap_frames more on either side
// (solved, then dropped), so windows are independent and run in parallel;
// time and memory grow linearly with the trial.

#include <cstdint>
#include <functional>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"

namespace mc {

struct SmoothOptions {
  // Marker noise (m, per coordinate) the marker term assumes.
  double marker_noise_m = 0.001;
  // Expected joint acceleration (RMS): rad/s^2 for rotational DOF, m/s^2 for
  // translations (the root, sliders). Smaller: smoother.
  // The defaults suit walking-pace motion (the virtual studio's procedural
  // motion is best served by ~3 rad/s^2, see README.md).
  double rotation_accel = 10.0;
  double translation_accel = 3.0;
  // Pull towards the per-frame solution, m^2 per rad^2 (or m^2), as weak as
  // the per-frame prior (MarkerIkOptions): it holds the redundant chains of
  // big models (human115's spine, scapulae), without which Levenberg-Marquardt
  // crawls along them (20+ iterations per window instead of 7), and moves
  // observed DOF by under 1 % of the correction (human41: joint RMS the same
  // to 0.001 deg as with 1e-6).
  double anchor_weight = 1e-4;
  int window_frames = 60;   // frames kept per window
  int overlap_frames = 15;  // frames solved and dropped on either side
  int max_iterations = 20;  // Ceres Levenberg-Marquardt iterations per window
  int threads = 1;          // windows in parallel

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

struct SmoothSummary {
  int64_t windows = 0;
  int64_t frames = 0;                 // frames refined
  int64_t iterations = 0;             // Ceres iterations, all windows
  int64_t windows_not_converged = 0;  // stopped at max_iterations or failed
  double initial_cost = 0;            // m^2, sum over windows (overlaps counted in each)
  double final_cost = 0;
  double seconds = 0;
};

// Supplies the measured markers of a frame, one row per model marker, NaN
// rows when missing. Called from several threads at once.
using MarkerTargetsLoader = std::function<void(int64_t frame, MarkerPositions* targets)>;

// Refines q (T x num_dof, row-major, NaN rows for frames without a pose) in
// place. time_s[t] is frame t's time (s), strictly increasing. Frames with a
// non-finite q are left alone and split the trial.
SmoothSummary SmoothPoses(const Model& model, const SmoothOptions& options,
                          const std::vector<double>& time_s, const MarkerTargetsLoader& load,
                          std::vector<double>* q);

}  // namespace mc
