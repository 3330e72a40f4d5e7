#pragma once

// The figures of a trial report, computed from the stage files at full
// precision: the summary table, per-marker counts, per-frame residuals,
// per-camera counts and reprojection errors, and what each section lacks.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/kinematics/model.h"
#include "formats/calibration/calibration_file.h"
#include "tools/mc-report/calibration_report_file.h"
#include "tools/mc-report/trial_inputs.h"

namespace mc {

// The report's sections that need data some inputs may not have.
inline constexpr const char* kSectionMarkers = "markers";               // labels
inline constexpr const char* kSectionSkeleton = "skeleton";             // pose (+ model)
inline constexpr const char* kSectionPoints = "points";                 // labels or points
inline constexpr const char* kSectionCameras = "cameras";               // calibration
inline constexpr const char* kSectionTimeline = "timeline";             // labels
inline constexpr const char* kSectionLabelResidual = "label_residual";  // labels + tracking pose
inline constexpr const char* kSectionIkResidual = "ik_residual";        // pose
inline constexpr const char* kSectionCentroids = "centroids";           // centroids
inline constexpr const char* kSectionReprojection = "reprojection";     // points (+ centroids)
inline constexpr const char* kSectionJointAngles = "joint_angles";      // pose

struct MarkerFigures {
  std::string name;
  int link = -1;  // in the model; -1 when the model does not know it
  int64_t measured = 0, predicted = 0, missing = 0;  // frames
  int gaps = 0;             // runs of frames without a measured position, between two measured ones
  int64_t longest_gap = 0;  // frames
};

struct TrialFigures {
  int64_t num_frames = 0;
  double frame_rate_hz = 0;
  int num_cameras = 0;         // of the calibration, else of the centroids or points file
  int64_t dropped_frames = 0;  // gaps in /frame_index

  std::optional<Calibration> calibration;
  std::optional<Model> model;

  std::vector<MarkerFigures> markers;                    // the labels file's markers
  double measured_fraction = 0, predicted_fraction = 0;  // of T*M marker-frames
  int gaps = 0;
  std::vector<int> worst_markers;  // indices into markers, fewest measured first (up to 5)

  // Per frame (empty when the section's data is missing). NaN: no value.
  std::vector<float> label_residual_mm;  // RMS of labeled markers vs the tracking pose's
  std::vector<float> ik_rms_mm, ik_max_mm;
  std::vector<float> point_residual_px;  // median reprojection RMS of the frame's points
  std::vector<int> num_points, num_unlabeled;
  int64_t failed_poses = 0;

  std::vector<std::string> camera_ids;
  std::vector<std::vector<int>> centroid_counts;  // [camera][frame]
  std::vector<int64_t> camera_missing_frames;     // per camera: status missing or incomplete
  // Per camera, over the trial: RMS distance (px) between each ray's centroid
  // and its point projected by the calibration; NaN without rays.
  std::vector<double> camera_reprojection_rms_px;
  std::vector<int64_t> camera_rays;

  std::optional<CalibrationReportData> calibration_report;  // when given
  std::vector<std::string> warnings;
  // Section -> what it lacks (a sentence naming the file it needs).
  std::map<std::string, std::string> missing;
};

// Computes the figures. Throws InputError naming the file when the embedded
// calibration or model does not parse.
TrialFigures ComputeTrialFigures(const TrialInputs& inputs);

}  // namespace mc
