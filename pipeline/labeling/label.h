#pragma once

// Labeling: unlabeled 3D points (a points file) and a subject model -> labeled
// markers, by the seed paper's predict -> label -> solve loop (tracker.h), started
// automatically from any pose (start.h).
//
// The trial is tracked forwards. Tracking starts at the first frame where the
// start search finds the subject; when it is lost (too few markers labeled
// for several frames), those frames are unlabeled again and the search
// resumes. Every start also runs the tracker backwards from the start frame
// over the frames no pass has labeled yet (those before the first start, and
// a lost window), so that a late start or a loss costs only the frames the
// backward pass cannot reach either. Last, the windows the forward pass
// tracked poorly are labeled again backwards (the rewind, rewind.h), and
// every label is checked along the points' own tracks (track_check.h).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/kinematics/model.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "pipeline/labeling/rewind.h"
#include "pipeline/labeling/start.h"
#include "pipeline/labeling/track_check.h"
#include "pipeline/labeling/tracker.h"

namespace mc {

enum class StartMode {
  kAuto,     // search the heading and refine the pose (start.h)
  kDefault,  // the model's default pose, centred on the points (the seed paper)
};
bool ParseStartMode(const std::string& text, StartMode* mode);
// "x", "y", "z", "-x", "-y", "-z" -> the unit vector; false for other text.
bool ParseUpAxis(const std::string& text, Eigen::Vector3d* up);

struct LabelOptions {
  std::string input_path;    // *.m3d.h5 (mc.points)
  std::string model_path;    // subject model YAML (mc.model)
  std::string markers_path;  // optional marker set YAML replacing the model's markers
  std::string output_path;   // *.labels.h5
  // The camera calibration when the points file carries none (e.g. points
  // imported from C3D); it gives the world's up axis.
  std::string calibration_path;
  // The up axis ("x", "y", "z", "-x", ...) instead of a calibration.
  std::string up_axis;
  StartMode start_mode = StartMode::kAuto;
  bool backward = true;  // label the frames before a start backwards from it
  // Label the windows the forward pass tracked poorly again backwards and
  // keep per frame the better pass (rewind.h).
  bool rewind = true;
  RewindOptions rewind_options;
  // Check the labels along the points' tracks through time (track_check.h).
  bool track_check = true;
  TrackCheckOptions track_check_options;
  TrackerOptions tracker;
  StartOptions start;
  int threads = 1;
  std::string command_line;  // provenance

  // Throws UsageError naming the option and the rule it breaks.
  void Validate() const;
};

struct LabelSummary {
  int64_t frames = 0;
  int markers = 0;
  int dof = 0;
  int64_t points = 0;
  int64_t labeled_marker_frames = 0;
  int64_t tracked_frames = 0;   // frames with a tracking pose
  int64_t backward_frames = 0;  // of those, labeled by a backward pass
  int rewind_windows = 0;       // poorly tracked windows labeled again backwards
  int64_t rewind_frames_run = 0;
  int64_t rewind_frames_relabeled = 0;  // frames whose labels the rewind replaced
  double rewind_seconds = 0;
  TrackCheckSummary track_check;
  double track_check_seconds = 0;
  int starts = 0;  // accepted start searches
  int start_attempts = 0;
  // Where no search was accepted: the frame of the best one, where tracking
  // started (StartOptions::fallback_fraction); -1 otherwise.
  int64_t fallback_start_frame = -1;
  int fallback_tries = 0;  // fallback starts tracked (the last kept if confirmed)
  int losses = 0;          // times tracking was lost
  int64_t dropped = 0;     // labels removed by the outlier test
  int64_t reacquired = 0;
  int64_t exchanged = 0;
  int64_t relabeled = 0;       // neighbourhood relabelings kept
  int64_t swaps_fixed = 0;     // label pairs exchanged by the swap check
  int64_t clusters_fixed = 0;  // turned clusters relabeled (cluster_check.h)
  // Per link of the model: turned clusters relabeled (a frame relabeled by
  // two passes counts twice), the first frame, its name.
  std::vector<int64_t> clusters_fixed_by_link, cluster_first_fixed_frame;
  std::vector<std::string> link_names;
  std::vector<int64_t> predictor_wins;  // per TrackerOptions::predictors
  std::vector<std::string> predictor_names;
  int64_t ik_iterations = 0;
  double seconds = 0;        // labeling only (no file I/O)
  double start_seconds = 0;  // of which in start searches

  std::string Report() const;  // a few lines for stderr
};

// The in-process core: labels every frame of `points` for `model`, `up`
// being the world's up direction. Fills *labels (its trial is points'; the
// model is not copied in). Throws InputError (naming options.input_path)
// when no frame's points fit the model.
LabelSummary LabelPoints(const Model& model, const PointsData& points, const Eigen::Vector3d& up,
                         const LabelOptions& options, LabelsData* labels);

// `labels`' unlabeled points rebuilt from `points` (the points file it was
// labeled from): per frame, every point no marker's point_index names.
void CollectUnlabeledPoints(const PointsData& points, LabelsData* labels);

}  // namespace mc
