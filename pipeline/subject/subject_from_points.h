#pragma once

// A new subject from unlabeled points (issue 20): a template model and
// marker set, and trials of unlabeled points (a static pose, a range of
// motion, any ordinary trial); labels and subject are found together.
//
//   1. Scale first: the template is scaled as a whole so that its standing
//      height (the up-extent of its markers in the default pose) matches the
//      point cloud's (the median over frames of each frame's robust extent).
//   2. Label with the current model (pipeline/labeling), the first rounds
//      with wide gates, a lenient start and a high outlier limit: the
//      template's segments may be 15 % and its markers 5 cm off. These loose
//      rounds label only short windows spread over the trial, each from its
//      own start (a track with a rough model and wide gates drifts into
//      wrong labels that fit each other), and keep for their calibration
//      the windows that fit it best (a start turned by half a turn
//      disagrees with the others).
//   3. Calibrate (subject_calibration.h) on the confident labels (and on
//      any labeled trials given as well): after a loose round briefly and
//      with the priors at the scaled template, after the others at the
//      template itself (its priors those of a calibration from labels).
//   4. After each calibration at the template's own priors, the mirror
//      check (subject_mirror.h): two markers of one side whose labels,
//      exchanged, agree much better with their twins' mirrored offsets
//      (and fit no worse) are exchanged and recalibrated.
//   5. Repeat 2-4, the gates shrinking to the labeler's own, until the
//      labels stop changing; the last labeling is with the final model.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/model.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "pipeline/labeling/label.h"
#include "pipeline/subject/subject_calibration.h"
#include "pipeline/subject/subject_frames.h"
#include "pipeline/subject/subject_links_only.h"
#include "pipeline/subject/subject_mirror.h"
#include "pipeline/subject/subject_template.h"

namespace mc {

// One trial of unlabeled points.
struct PointsTrial {
  std::string path;  // for messages
  const PointsData* points = nullptr;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  // the world's up direction
};

struct SubjectFromPointsOptions {
  SubjectCalibrationOptions calibration;
  // The labeler's settings of the last rounds (the first rounds widen its
  // gates by the schedule below).
  LabelOptions label;
  // Per loose round: the start's acceptance gate and the tracker's gate and
  // outlier limit are max(label's, these) (m); the rounds after them use
  // label's own.
  std::vector<double> loose_accept_gate_m = {0.06, 0.035};
  std::vector<double> loose_gate_m = {0.1, 0.07};
  std::vector<double> loose_outlier_m = {0.04, 0.02};
  // ... and a start must explain this fraction of the markers within its
  // (wide) gate, not the labeler's 0.6: a wide gate lets a wrong pose
  // explain 60 %, and the calibration then fits the labels it gives (PiG
  // walk seed 3: 88.9 % right with 0.6, 100 % with 0.8). When no frame
  // reaches it, the labeler's own fraction.
  double loose_min_fraction = 0.8;
  // The loose rounds label only short windows spread over each trial,
  // each from its own start search (in the window's first frame), not the
  // whole trial tracked: with the template's errors and wide gates a track
  // drifts within tens of frames into labels that are all wrong yet fit
  // each other (CMU 85_02, damage seed 5: 771 of 17,600 round-0 labels
  // right; the alternation then converged to 96.9 %). 0 windows: the whole
  // trial tracked.
  int start_windows = 24;
  int start_window_frames = 10;
  // A loose round's calibration drops the windows that started wrong (CMU
  // 85_02: the body turned by half a turn, left for right and front for
  // back, explains as many markers within the loose gate; 7 of 16 windows
  // of seed 1). They may be nearly half, so the reference is the core: the
  // half of the windows that fit the calibration on all of them best,
  // calibrated alone. Then a window is dropped only when its median IK
  // residual with the core's calibration is over this times the core's
  // median window's and over the calibration's marker sigma (>= 1).
  double window_keep_ratio = 2.0;
  // The first calibration of a loose round with windows, on all of them,
  // only ranks them (the core is the better half): at most these iterations.
  int window_rank_max_iterations = 10;
  // ... in the first loose round only; the later ones rank their windows by
  // the model they labeled with (false: by a short fit in every round).
  bool rank_windows_by_last_model = true;
  // The calibrations after loose rounds: at most these iterations and frames.
  // 50 frames, not 100: the loose fits only seed the next labeling, and
  // they were most of the time (CMU 85_02, 5 damage seeds: 0.69-1.09 of the
  // CPU time, two seeds taking one round more; labels 99.987-100 % -> 100 %;
  // PiG walk 0.62-0.77, labels 100 % both).
  int loose_max_iterations = 20;
  int loose_max_frames = 50;
  bool scale_first = true;
  // Step 4 (off: the labels as the alternation finds them).
  bool mirror_check = true;
  MirrorCheckOptions mirror;
  int max_rounds = 8;
  // Converged: at most this fraction of the labeled marker-frames changed
  // point from one round with the labeler's own gates to the next.
  double converged_fraction = 0.001;
  // Labels under this confidence (the tracker's, 0..1) are not calibrated on.
  double min_confidence = 0.05;
  // A marker labeled in under this fraction of the frames of every trial is
  // reported as not found.
  double found_fraction = 0.05;
  // Links-only markers (offsets left out): the alternation runs without
  // them; then each is searched among the points no marker holds, and where
  // some are found the alternation runs again with them (strict gates).
  LinksOnlyFindOptions links_only;
  int threads = 1;

  // Throws UsageError naming the option and the rule it breaks
  // (OptionsError naming the field for the window rule).
  void Validate() const;
};

struct CalibrationRound {
  int round = 0;
  double accept_gate_m = 0, gate_m = 0, outlier_m = 0;  // the labeler's
  int64_t labeled = 0;                                  // marker-frames labeled, all points trials
  int64_t changed = -1;       // marker-frames whose point changed from the last round (-1: first)
  int64_t calibrated_on = 0;  // confident labels handed to the calibration
  int windows = 0;            // loose rounds: windows labeled (0: the whole trial tracked)
  int windows_kept = 0;       // and calibrated on (the others started wrong)
  double calibration_rms_m = NAN;  // of the calibration after it (NaN: none, the last round)
  double seconds = 0;
  double label_seconds = 0;        // of which labeling (all points trials)
  double start_seconds = 0;        // of that, start searches
  double calibration_seconds = 0;  // and the calibration after it
  int fits = 0;                    // joint fits it ran (CalibrateSubject, mirror check included)
  int frames_fitted = 0;           // frames in the joint fit of the calibration it kept
};

struct SubjectFromPointsSummary {
  double template_height_m = 0;  // up-extent of the template's markers, default pose
  double cloud_height_m = 0;     // the points' (median per-frame robust extent)
  double scale = 1;              // applied to the template first
  std::vector<CalibrationRound> rounds;
  bool converged = false;
  std::vector<std::string> markers_not_found;  // never (or rarely) labeled
  // The links-only markers, found or not (those not found are written with
  // weight 0: no offset to label them by).
  std::vector<LinksOnlyMarkerResult> links_only;
  int links_only_rounds = 0;  // of `rounds`, the labelings after they (or placeholders) joined
  // Links-only markers the labeled trials (--trial) label: they place them,
  // and the alternation starts from the labeled trials' calibration (scale
  // 1, the labeler's own gates) instead of the scaled template. Empty: the
  // scaled template started.
  std::vector<std::string> links_only_labeled;
  double labeled_start_rms_m = NAN;              // that calibration's residual, all frames
  int mirror_pairs = 0;                          // markers with a twin, in pairs
  std::vector<MirrorExchange> mirror_exchanges;  // tried by the mirror check, accepted or not
  std::vector<MirrorSkip> mirror_skipped;        // not recalibrated: refused before, same evidence
  std::vector<LabelSummary> last_labeling;       // per points trial
  SubjectCalibrationSummary calibration;         // the last calibration
  double seconds = 0;

  std::string Report() const;  // lines for stderr
  // The calibration's JSON report with a "from_points" object added.
  std::string Json() const;
};

struct SubjectFromPointsResult {
  Model model;                     // calibrated (name: the template's)
  std::vector<LabelsData> labels;  // per points trial, labeled with `model` (no model copied in)
  SubjectFromPointsSummary summary;
};

// Links-only markers that `labeled_trials` label are placed by those labels:
// the points' search then starts from the labeled trials' calibration, and
// the points' labels of those markers join the later calibrations.
// Throws InputError naming the marker set when too few of its markers give an
// offset (or are labeled in `labeled_trials`) to start from (subject_links_only.h), naming the
// trial when its points are in the wrong unit (the cloud is not 0.5-2 times the template's height),
// when no subject fits (the labeler never starts), or when the calibration finds no usable frame.
SubjectFromPointsResult CalibrateSubjectFromPoints(const SubjectTemplate& subject_template,
                                                   const std::vector<TrialMarkers>& labeled_trials,
                                                   const std::vector<PointsTrial>& points_trials,
                                                   const SubjectFromPointsOptions& options);

// The up-extent of a frame's points, robust to a stray point: from the
// second lowest to the second highest, of the points within 1.2 m
// (horizontally) of their median. 0 for fewer than 4 points.
double RobustUpExtent(const Eigen::Vector3d* points, int num_points, const Eigen::Vector3d& up);

// The median of RobustUpExtent over the frames with at least min_points.
double CloudHeight(const PointsData& points, const Eigen::Vector3d& up, int min_points);

// The template's markers' up-extent (RobustUpExtent) in its default pose,
// the model's own up being +z.
double TemplateHeight(const Model& model);

// `model` scaled as a whole by s: every segment and every marker offset.
Model ScaledModel(const Model& model, double s);

}  // namespace mc
