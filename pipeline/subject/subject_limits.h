#pragma once

// Joint limits the trial's motion presses against (issue 20): with a
// links-only marker set the joint fit bounds the poses softly by the
// template's limits (SubjectBundleOptions::limit_sigma), and a subject whose
// range exceeds them (BTKData shd01: the arm past human41's shoulder limits)
// is then fitted, labeled and solved with poses stopped at the limit, its
// markers missed by centimetres there. A coordinate counts as pressed when
//   - the joint fit leaves it past one of its limits by min_excess in at
//     least min_frames (and min_frame_fraction) of the fitted frames, even
//     though the bound costs it, or the IK through every frame (which keeps
//     the limits) holds it at the limit in as many of all frames, and
//   - the marker IK through every frame with that limit opened (probe_*)
//     goes past the old limit in at least min_frames frames and fits those
//     frames' markers clearly better (RMS at least min_improvement lower).
// Such a limit is widened to the farthest excess plus a margin; the
// subject model carries the widened limit (the labeler and mc-solve read
// it), the report lists each (WidenedLimit).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/model.h"
#include "pipeline/subject/subject_frames.h"

namespace mc {

struct LimitWideningOptions {
  bool enabled = true;
  double min_excess = 0.02;          // rad (m for a translation) past the limit
  int min_frames = 5;                // frames past the limit, fitted and by IK
  double min_frame_fraction = 0.02;  // of the fitted frames
  double margin_rad = 0.0873;        // added beyond the farthest excess (5 degrees)
  double margin_m = 0.01;            // the same for a translation
  double min_improvement = 0.1;      // relative RMS drop in the frames past the limit
  // Only when the calibrated model fits the trial (RMS over all frames by IK
  // at most this): a poor fit's poses say little about the subject's range
  // (the dev set's nick_squat, 34 mm: three limits widened, labels worse).
  double max_fit_rms_m = 0.015;
  // The IK's test opens a pressed limit by this beyond the fit's excess.
  double probe_rad = 0.5;
  double probe_m = 0.05;

  // Throws OptionsError naming the field.
  void Validate() const;
};

struct WidenedLimit {
  std::string coordinate;  // "shoulder_l.rx"
  bool upper = true;       // which side
  bool rotational = true;  // rad, else m
  double template_limit = 0;
  double limit = 0;           // the widened one (written into the model)
  int fitted_frames = 0;      // of the joint fit's frames, past the old limit by min_excess
  int frames = 0;             // of all frames by IK with the widened limit, the same
  double rms_at_limit_m = 0;  // marker RMS in those frames with the old limit
  double rms_widened_m = 0;   // and with the widened one
};

// Widens the limits of `model` that the fitted poses (the joint fit's, one
// per fitted frame) press against and that the IK confirms (see above).
// all_frames: in, the IK frames with `model` (SolveFramePoses); out, with
// the widened model when any limit was widened. Returns the widened limits.
std::vector<WidenedLimit> WidenPressedLimits(const std::vector<Eigen::VectorXd>& fitted_poses,
                                             const std::vector<TrialMarkers>& trials,
                                             const FramePoseOptions& pose_options, int threads,
                                             const LimitWideningOptions& options, Model* model,
                                             std::vector<FrameCandidate>* all_frames);

}  // namespace mc
