#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/kinematics/model.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/truth.h"
#include "tools/mc-eval/eval_common.h"

namespace mc {

// The error of one joint (a link whose joint has rotational coordinates:
// free, ball, universal, hinge): per frame the angle of R_trueᵀ·R_est, where R
// is the link's rotation in its parent (LinkLocalRotation).
struct JointScore {
  std::string name;  // the link's name
  int link = -1;
  double rms_deg = kEvalNaN;
  double max_deg = kEvalNaN;
};

// How a pose file compares with the true generalized coordinates.
struct PoseScore {
  int64_t frames = 0;
  int64_t scored_frames = 0;        // estimated and true q finite
  int64_t unscored_frames = 0;      // a NaN in the estimate (failed frames) or the truth
  std::vector<JointScore> joints;   // in link order
  double angle_rms_deg = kEvalNaN;  // over every joint-frame
  double angle_max_deg = kEvalNaN;
  double root_rms_mm = kEvalNaN;  // position of the root link's origin in the world
  double root_max_mm = kEvalNaN;
  // The fit residuals the pose file reports (residual_rms_m, residual_max_m):
  // RMS of the per-frame RMS values and the largest per-frame maximum, over the
  // frames where they are finite.
  double residual_rms_mm = kEvalNaN;
  double residual_max_mm = kEvalNaN;
};

// Scores `pose` against `truth` with the kinematic tree `model` (the one the
// pose file embeds in /model). The model's coordinates must be the file's
// /coordinate_names, and every joint must have the same set of coordinates in
// the truth (matched by name, "<link>.<coordinate>", in any order); otherwise
// InputError (without a file name; the caller adds it) names the joint.
PoseScore ScorePose(const PoseData& pose, const Model& model, const TruthData& truth);

}  // namespace mc
