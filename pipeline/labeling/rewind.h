#pragma once

// Rewind: after the forward pass, the windows it tracked poorly are labeled
// again backwards, from the first well-tracked frame after each window, and
// every frame keeps the better pass by the tracker's own evaluation. A fast
// limb that the forward tracker lost (its markers unlabeled while their
// points are there, re-acquired only frames later) is often easy to follow
// from the other side, where the tracker arrives with the limb labeled.
//
// Poor frames are found without any knowledge of the truth, from the labels
// and points alone: a weighted marker left unlabeled while a point that no
// marker took lies near where the frame's tracking pose puts it; and the
// frames before a marker's re-acquisition through which its point can be
// followed back among the free points (constant velocity, a gate): the
// marker was there, the tracker had lost it (a limb far from its held pose).
// A marker that was hidden leaves no such track.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"
#include "formats/stage/points_file.h"
#include "pipeline/labeling/backward_run.h"
#include "pipeline/labeling/tracker.h"
#include "pipeline/labeling/trial_labels.h"

namespace mc {

struct RewindOptions {
  // An unlabeled marker with a free point (one no marker took) this close to
  // its position at the frame's tracking pose makes the frame poor...
  double free_point_m = 0.04;
  // A re-acquired marker's point is followed back through its gap among the
  // free points, each frame within this gate (plus half the last step's
  // length) of the constant-velocity extrapolation.
  double trace_gate_m = 0.1;
  // The backward run starts at the first frame after a window that is not
  // poor and has no re-acquired or relabeled marker, searched this far.
  int max_seed_search_frames = 10;
  // Poor frames this close are one window (the frames between are poor too).
  int join_frames = 3;
  // The backward run goes on past a window's first frame until its labels
  // equal the forward pass's in agree_frames frames in a row, at most
  // max_lead_frames past it (measured on CMU 131_01 and 85_02: 8 and 20
  // label alike, 3 loses 131_01 human115/20 frames, 0 more).
  int agree_frames = 2;
  int max_lead_frames = 8;

  // Throws std::invalid_argument naming the field and the rule it breaks.
  void Validate() const;
};

struct RewindWindow {
  int64_t first = 0, last = 0;  // poor frames [first, last]
};

struct RewindSummary {
  int windows = 0;
  int64_t frames_run = 0;        // frames the backward runs labeled
  int64_t frames_relabeled = 0;  // of those, frames where the rewind's labels were kept
};

class Rewinder {
 public:
  // tracker: a tracker for the model with tracker_options, used for the
  // backward runs (its state is replaced). max_points: the largest frame's
  // point count.
  Rewinder(const Model& model, const RewindOptions& options, const TrackerOptions& tracker_options,
           Tracker* tracker, int max_points);

  // The poor windows of `labels` (ascending, disjoint).
  std::vector<RewindWindow> FindPoorWindows(const PointsData& points, const TrialLabels& labels);

  // Labels every window backwards and merges per frame: the forward labels
  // with the markers only the backward run labeled (on points the forward
  // pass left free) added, when the IK on them keeps every residual under
  // the trial's outlier limit; else the better pass by FirstIsBetter. Frames
  // the rewind changed get their re-acquired flags recomputed in forward
  // time.
  RewindSummary Run(const PointsData& points, const std::vector<RewindWindow>& windows,
                    TrialLabels* labels);

  // The tracker's evaluation of two labelings of one frame: more markers
  // labeled, unless the squared residual they add exceeds the outlier limit's
  // square per added label (NaN RMS: more labels win); then a clearly lower
  // RMS residual.
  static bool FirstIsBetter(int labeled_a, double rms_a, int labeled_b, double rms_b,
                            double outlier_limit_m);

 private:
  // Runs backwards from `seed` (a tracked frame after the window) and merges.
  void RewindFrom(const PointsData& points, int64_t seed, int64_t first, TrialLabels* labels,
                  RewindSummary* summary);
  void MarkPoorFrames(const PointsData& points, const TrialLabels& labels);
  // The frame after a window whose pose seeds its backward run; -1 none.
  int64_t SeedFrame(const TrialLabels& labels, int64_t last) const;
  // Frame t's forward labels with the run's additions (the run's frame as it
  // is where it labels the forward markers alike), else solved; false when
  // the run adds nothing or a residual of the solve exceeds limit_m_.
  bool MergeAdditions(const PointsData& points, int64_t t, TrialLabels* labels);

  const Model& model_;
  RewindOptions options_;
  TrackerOptions tracker_options_;
  Tracker* tracker_;
  double limit_m_ = 0;  // the trial's outlier limit (TrackerOptions, median RMS)
  MarkerIkWorkspace ik_workspace_;
  MarkerIkSummary ik_summary_;
  MarkerPositions targets_;
  Eigen::VectorXd merged_q_;
  KinematicsData fk_;
  std::vector<uint8_t> poor_, replaced_, point_taken_;
  std::vector<uint8_t> added_;     // per marker: labeled by the run alone
  std::vector<uint8_t> dof_seen_;  // per DOF: by a forward label
  // Per marker, while finding poor frames: the point followed back, its step.
  std::vector<uint8_t> tracing_;
  std::vector<Eigen::Vector3d> trace_point_, trace_step_;
  BackwardRun run_;     // the backward runs, on tracker_
  double run_rms_ = 0;  // of the run's frame
  std::vector<Eigen::VectorXd> history_;
};

}  // namespace mc
