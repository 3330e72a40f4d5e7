#pragma once

// mc-calibrate subject: fits a template skeleton and marker set to one
// subject's labeled trials: where each marker sits on its link and how long
// each segment is, jointly with the poses of the frames that cover the
// subject's range of motion (see README.md here, "## subject").
//
//   1. Marker IK through every frame of every trial with the template
//      (markers without a template offset placed first from the others).
//   2. Frames for coverage: farthest-point sampling in joint space among the
//      frames with enough markers and a sane IK residual (or --frames).
//   3. The joint Ceres estimate of subject_bundle.h.
//   4. Marker IK through every frame again with the calibrated model: the
//      residuals reported for all frames.
//   5. Which parameters the data did not determine (marginal covariance).
//   With a links-only set, between 3 and 4: the joint limits the trial's
//   motion presses against are widened (subject_limits.h).

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "core/kinematics/model.h"
#include "core/util/json_object.h"
#include "pipeline/subject/subject_bundle.h"
#include "pipeline/subject/subject_frames.h"
#include "pipeline/subject/subject_limits.h"
#include "pipeline/subject/subject_template.h"

namespace mc {

struct SubjectCalibrationOptions {
  bool symmetric = false;    // left and right segments share their length scale
  int max_frames = 200;      // frames chosen for coverage
  std::string frame_ranges;  // --frames: these rows of each trial instead (all of them fitted)
  double min_marker_fraction = 0.7;  // of the marker set, for a frame to be used
  double max_residual_ratio =
      3.0;  // frames whose template IK residual is above this x median are skipped
  SubjectBundleOptions bundle;
  double offset_prior_sigma_m = 0.05;         // template offsets
  double unknown_offset_prior_sigma_m = 0.2;  // offsets the data placed
  // A parameter is undetermined when its posterior sigma is above this
  // fraction of its prior sigma: the data did not at least halve it.
  double undetermined_ratio = 0.5;
  // Positions this much (and twice) farther than usual from most of their
  // neighbours are left out as labeled wrong (DropStrayPositions,
  // subject_frames.h).
  double stray_excess_m = 0.1;
  // Limits the trial presses against are widened (subject_limits.h), where
  // the joint fit bounds the poses by them (limit_sigma, links-only sets).
  LimitWideningOptions widen_limits;
  // Where the joint fit bounds the poses by the limits and stops unconverged,
  // a second fit starts with this fraction of bundle.max_iterations without
  // the bound and gives the rest to the bounded fit from there; the fit with
  // the lower bounded cost is kept (0: only the fit bounded from the start).
  double free_stage_fraction = 0.5;
  // The second fit is first run as a screen with at most this many
  // iterations (free_stage_fraction of them free); only where the screen's
  // bounded cost is already below the first fit's final cost does it go on
  // (bounded) to the full bundle.max_iterations. With a budget at or under
  // it, the screen is the whole second fit. At mc-calibrate's defaults (100
  // iterations) a second fit that would not be kept (nick_squat) costs 20
  // iterations, not 100.
  int free_stage_screen_iterations = 20;

  // Throws UsageError naming the option and the rule it breaks.
  void Validate() const;
};

struct SegmentResult {
  std::string link, parent;
  std::string scale_name;  // the scale it shares (symmetric: "knee_l+knee_r")
  double template_length_m = 0;
  double length_m = 0;
  double sigma_relative = 0;  // posterior sigma of its scale
  bool determined = true;
};

struct MarkerResult {
  std::string name, link;
  bool template_offset_known = true;
  Eigen::Vector3d template_offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_m = Eigen::Vector3d::Zero();
  // The data fix the offset: its posterior sigma is under undetermined_ratio
  // of its prior's on every axis, and its link frame cannot turn unseen.
  bool determined = true;
  // Non-empty when the marker's link frame can turn unseen (subject_gauge.h):
  // "about the neck joint (any axis)", "about the ankle_l joint's axis".
  std::string unobservable_turn;
  // Residuals |fit - measured|: over the calibration frames (the joint fit)
  // and over every usable frame of the trials (IK with the calibrated model).
  int calibration_frames = 0;
  double calibration_rms_m = 0, calibration_max_m = 0;
  int all_frames = 0;
  double all_rms_m = 0, all_max_m = 0;
};

// A decoy found in the labeled trials (subject_links_only.h FindDecoys).
struct DecoyResult {
  Marker decoy;               // named decoy1, decoy2, ...; weight 0
  std::string link;           // its link's name
  double frame_fraction = 0;  // of the frames searched: a point of its cluster in them
  double spread_m = NAN;      // RMS distance of the cluster's points from its offset
};

struct SubjectCalibrationSummary {
  std::string template_name;
  int num_trials = 0;
  int frames_total = 0;       // rows of all trials
  int frames_candidates = 0;  // with enough markers, solved by IK
  int frames_used = 0;        // in the joint fit
  int num_scales = 0;
  int num_markers = 0;
  bool symmetric = false;
  SubjectBundleSummary bundle;  // the joint fit kept (with a free stage: its bounded rest)
  // Where the poses are bound by the limits and the first fit stopped
  // unconverged (free_stage_fraction > 0): the fit bounded from the start,
  // the second fit's stage without the bound and its bounded rest, and
  // whether the second was kept (the lower cost).
  SubjectBundleSummary bounded_from_start, free_stage, free_stage_rest;
  bool free_stage_kept = false;
  // The second fit stopped at its screen (free_stage_screen_iterations):
  // behind the first fit there; free_stage_rest is the screen's.
  bool free_stage_screened = false;
  double template_rms_m = 0;     // IK with the template, calibration frames
  double calibration_rms_m = 0;  // the joint fit, calibration frames
  double all_frames_rms_m = 0;   // IK with the calibrated model, all usable frames
  double all_frames_max_m = 0;
  std::vector<SegmentResult> segments;
  std::vector<MarkerResult> markers;
  std::vector<std::string> undetermined;     // "length of head", "offset of LFHD", ...
  std::vector<WidenedLimit> widened_limits;  // written into the model
  std::vector<DecoyResult> decoys;           // written into the model (its decoys: list)
  std::vector<std::string> warnings;
  double seconds = 0;

  std::string Report() const;  // lines for stderr
  std::string Json() const;    // the --report file
  JsonObject AsJsonObject() const;
};

struct SubjectCalibrationResult {
  Model model;
  SubjectCalibrationSummary summary;
};

// Throws InputError when no frame has enough markers.
SubjectCalibrationResult CalibrateSubject(const SubjectTemplate& subject_template,
                                          const std::vector<TrialMarkers>& trials,
                                          const SubjectCalibrationOptions& options);

}  // namespace mc
