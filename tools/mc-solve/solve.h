#pragma once

// mc-solve: joint angles from labeled marker trajectories. Each frame is one
// marker IK solve (core/kinematics/marker_ik.h) warm-started from the
// previous frame's solution; a frame whose residual jumps is solved again from
// the model's default pose, rigidly placed on the markers, and the better of
// the two is kept.
//
// Frames are cut into fixed chunks of kSolveChunkFrames; each chunk starts
// kSolveWarmupFrames earlier (those frames are solved and dropped) from the
// rigidly placed default pose, so that chunks run in parallel and the output
// does not depend on the number of threads.

#include <cstdint>
#include <string>
#include <vector>

#include "tools/mc-solve/smooth.h"

namespace mc {

inline constexpr int kSolveChunkFrames = 256;
inline constexpr int kSolveWarmupFrames = 8;

struct SolveOptions {
  std::string input_path;   // *.labels.h5
  std::string output_path;  // *.pose.h5
  // A subject model YAML (mc.model) or an OpenSim model (*.osim); empty: the model embedded in the
  // labels file (/model).
  std::string model_path;
  // --ik-setup: an OpenSim IK setup (Setup_IK.xml): its marker tasks'
  // weights (markers without an applied task get 0), its coordinate tasks as
  // per-DOF priors towards their values, its time range selects the frames
  // (ik_setup_apply.h). --marker-weight still overrides single markers.
  std::string ik_setup_path;
  // "NAME=W": marker NAME's weight becomes W (>= 0; 0 ignores the marker).
  std::vector<std::string> marker_weights;
  // The motion prior towards the previous frame's pose (MarkerIkOptions'
  // prior_rotation_weight and prior_translation_weight, m^2 per rad^2 or m^2).
  // Near 0 (1e-9) for exact synthetic data.
  double prior_weight = 1e-4;
  int max_iterations = 20;  // per solve (MarkerIkOptions::max_iterations)
  // A frame's RMS residual jumped when it exceeds flip_ratio x the running
  // median of the last frames and flip_min_rms_m: it is then solved again
  // from the rigidly placed default pose.
  double flip_ratio = 3.0;
  double flip_min_rms_m = 0.010;
  int threads = 1;
  // --smooth: after the per-frame solve, a batch refinement over windows with
  // a smoothness term (smooth.h); smooth_options.threads is set from threads.
  bool smooth = false;
  SmoothOptions smooth_options;
  std::string command_line;  // provenance

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

struct SolveSummary {
  int64_t frames = 0;
  int64_t converged = 0;        // kPoseConverged (hit limit included)
  int64_t hit_limit = 0;        // kPoseHitLimit
  int64_t max_iterations = 0;   // usable pose, the solver stopped at max_iterations
  int64_t too_few_markers = 0;  // kPoseTooFewMarkers
  int64_t failed = 0;           // kPoseFailed (q NaN)
  int64_t recovered = 0;        // kPoseRecoveredFlip
  int num_dof = 0;
  int num_markers_used = 0;  // model markers found in the file
  // The file's markers the model lacks (ignored) and the model's markers the
  // file lacks (always missing).
  std::vector<std::string> ignored_markers, absent_markers;
  double median_iterations = 0;  // per frame, retries included
  double p99_iterations = 0;
  double rms_residual_m = 0;  // RMS over usable frames of the per-frame RMS residual
  double seconds = 0;         // solving only (per-frame)
  bool smoothed = false;
  SmoothSummary smooth;  // with --smooth

  std::string Report() const;  // a few lines for stderr
};

// Reads the labels file, solves every frame, writes the pose file atomically.
// Throws InputError naming the file for bad input: not a labels file, no
// model (none embedded and no model_path), a bad model, fewer than 3 of the
// model's markers in the file, a --marker-weight naming no model marker.
SolveSummary RunSolve(const SolveOptions& options);

}  // namespace mc
