#pragma once

// The seed paper's tracking loop for one subject, frame by frame:
//   predict  every predictor of the set (polynomials of order K through the
//            last F poses, predictor.h) gives a pose; forward kinematics
//            gives its markers;
//   label    each prediction is labeled (assignment.h) and the one with the
//            lowest assignment cost wins ("multiple motion prediction");
//   solve    marker IK (core/kinematics) on the labeled markers, warm-started
//            at the winning prediction and pulled towards it;
//   verify   a labeled marker whose residual exceeds the outlier limit (a
//            multiple of the running median RMS residual) is a likely swap
//            or ghost: the worst is unlabeled and the pose solved again;
//   extend   markers still unlabeled are matched to the points left over
//            around the solved pose (re-acquisition), and kept only if the
//            solve that includes them leaves their residual under the limit.
// DOF that no labeled marker sees keep their last value (a hidden limb is
// carried by the pose, not extrapolated away), and an unseen marker's gate
// widens with the length of its gap, so that it is found again when it
// reappears. The tracker knows nothing of time direction: a backward pass
// feeds it the frames in reverse.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"
#include "pipeline/labeling/assignment.h"
#include "pipeline/labeling/predictor.h"
#include "pipeline/labeling/swap_check.h"

namespace mc {

struct TrackerOptions {
  // The predictors run every frame; the first whose history is available is
  // also the fallback. Constant velocity (K1F2), constant acceleration (K2F3),
  // and two smoother fits (K2F6, K1F4).
  std::vector<PredictorSpec> predictors = {{1, 2}, {2, 3}, {2, 6}, {1, 4}};
  AssignmentMethod assignment = AssignmentMethod::kExact;
  // Gate radius around a predicted marker (m), widened by gap_gate_growth_m
  // per frame the marker has been unseen, up to max_gate_m.
  double gate_m = 0.05;
  double gap_gate_growth_m = 0.01;
  // ... and by this fraction of the marker's predicted motion since the last
  // frame: fast markers (a swinging foot at 30 Hz moves 10+ cm per frame) are
  // predicted less well.
  double speed_gate_fraction = 0.4;
  double max_gate_m = 0.15;
  // Outlier limit on a labeled marker's IK residual: max(outlier_min_m,
  // outlier_ratio x the running median of the frames' RMS residuals).
  double outlier_min_m = 0.008;
  double outlier_ratio = 6.0;
  int max_outlier_drops = 4;  // per frame
  // Rounds of labeling again around the solved pose (and solving again when
  // the labels changed).
  int refine_rounds = 2;
  // An unlabeled marker with a point left within this distance of its
  // solved position (plus gap_gate_growth_m per frame unseen, up to twice
  // this) triggers a local relabeling of the markers on its link, the
  // adjacent links, and the whole subtree below its nearest ancestor link
  // with a labeled marker (a limb that was hidden), ICP-style with gates
  // shrinking from that distance; kept when it labels more markers within
  // the outlier limit. 0: never.
  double relabel_gate_m = 0.25;
  // Swap check (swap_check.h) on labeled pairs ambiguous at the prediction:
  // each one's point inside the other's gate, the exchange costing at most
  // swap_extra_cost more (normalised assignment cost). 0: never.
  // 2 (any pair within each other's gates; measured: 0.5-1.5 left a 20-marker
  // hand swapped on CMU 131_01).
  double swap_extra_cost = 2.0;
  SwapCheckOptions swap;
  // Lost: fewer labeled markers than max(ik.min_markers, lost_fraction x
  // markers) for lost_frames frames in a row.
  double lost_fraction = 0.25;
  int lost_frames = 8;
  MarkerIkOptions ik = DefaultIkOptions();

  static MarkerIkOptions DefaultIkOptions() {
    MarkerIkOptions ik;
    ik.max_iterations = 10;
    return ik;
  }
  // Throws std::invalid_argument naming the field and the rule it breaks.
  void Validate() const;
};

// One frame's labels, written by Tracker::Step into the caller's arrays.
struct FrameLabelsView {
  int32_t* point_of_marker = nullptr;  // M: index into the frame's points, -1 none
  uint8_t* flags = nullptr;            // M: kLabel* bits
  float* confidence = nullptr;         // M: 0..1, NaN when unlabeled
  double* q = nullptr;                 // DOF: the solved pose
};

struct TrackStep {
  int num_labeled = 0;
  int num_dropped = 0;        // unlabeled by the outlier test
  int num_reacquired = 0;     // labeled after a gap
  int num_exchanged = 0;      // labels not on the marker's nearest point
  int num_relabeled = 0;      // neighbourhood relabelings kept
  int num_swaps_fixed = 0;    // label pairs exchanged by the swap check
  int predictor = -1;         // index of the winning predictor
  double cost = 0;            // its assignment cost (normalised, see assignment.h)
  double rms_residual_m = 0;  // of the labeled markers after the solve; NaN none
  int ik_iterations = 0;
  bool lost = false;  // tracking lost with this frame (the caller re-initialises)
};

class Tracker {
 public:
  // max_points: the largest frame's point count (buffers are sized once).
  Tracker(const Model& model, const TrackerOptions& options, int max_points);

  // Starts (or restarts) tracking at pose q: the history holds q alone, every
  // marker counts as seen.
  void Start(const Eigen::VectorXd& q);
  // The same with a known motion: poses[0] oldest, poses.back() the current
  // pose (at most the history's capacity is kept).
  void Start(const std::vector<Eigen::VectorXd>& poses);
  bool tracking() const { return tracking_; }
  const Eigen::VectorXd& pose() const { return history_.Get(0); }

  // Labels one frame; allocation-free once the buffers are sized.
  TrackStep Step(const Eigen::Vector3d* points, int num_points, const FrameLabelsView& out);

  // The outlier limit now (m).
  double OutlierLimit() const;

 private:
  void Solve(const Eigen::VectorXd& prior, TrackStep* step);
  void RelabelNeighbourhoods(const Eigen::Vector3d* points, int num_points, double limit,
                             TrackStep* step);
  // The markers labeled now, or -1 when the solve is unusable or a labeled
  // residual exceeds limit.
  int LabeledWithinLimit(double limit) const;
  double LabeledRmsResidual() const;  // of the labeled markers; 0 none
  // A ball joint whose subtree has several markers but one labeled now, the
  // others hidden for kLongHiddenFrames or more (an upper arm's elbow marker
  // while the forearm is hidden) leaves its twist free, and the prediction
  // extrapolates it without end: such joints start from and are pulled
  // towards their last value instead (q_, prior_).
  void HoldThinlySeenBallJoints();
  static constexpr int kLongHiddenFrames = 10;
  // Whether one link is the other or one of its ancestors.
  bool OnOneChain(int link_a, int link_b) const;
  // Whether the markers on `link` and its ancestors up to the nearest one
  // with a labeled marker (link_labeled_) give more coordinates (3 each)
  // than those links have DOF.
  bool HiddenChainOverdetermined(int link) const;
  // Whether marker m, on a link without labeled markers below a labeled
  // ancestor, could reach `point` by turning the rotational joints between
  // (at the pose before the relabeling, saved_origins_; within
  // max(limit, kReachToleranceM)).
  bool WithinReach(int m, const Eigen::Vector3d& point, double limit) const;
  static constexpr double kReachToleranceM = 0.02;
  static constexpr int kMaxReachTries = 6;  // per relabeling
  void ComputeResiduals();
  void SetTargets(const Eigen::Vector3d* points);
  // Unlabels the worst marker while its residual exceeds limit (at most
  // max_outlier_drops), solving again each time; returns how many.
  int DropOutliers(double limit, TrackStep* step);
  // Marker m's gate around a prediction: the base gate, wider after a gap
  // and for a fast marker; 0 for markers without weight (they never label).
  double PredictionGate(int m, const Eigen::Vector3d& predicted) const;
  // The swap check around the winning prediction.
  void CheckSwaps(const Eigen::Vector3d* points, const Eigen::VectorXd& predicted_pose,
                  TrackStep* step);
  const KinematicsData& SolvedKinematics();

  const Model& model_;
  TrackerOptions options_;
  std::vector<std::vector<double>> weights_;
  PoseHistory history_;
  KinematicsData fk_;
  MarkerIkWorkspace ik_workspace_;
  LabelAssigner assigner_;
  SwapChecker swap_checker_;
  MarkerIkWorkspace swap_workspace_;
  std::vector<Eigen::Vector3d> swap_predicted_;
  std::vector<double> swap_gate_;
  // The labels before the swap check, and the RMS residual rise that undoes
  // an exchange moving a marker of a rigidly fitted link.
  std::vector<int> labels_before_swap_;
  std::vector<uint8_t> exchanged_before_swap_;
  static constexpr double kSwapResidualRise = 2.0;
  bool tracking_ = false;
  int lost_count_ = 0;
  // Per marker.
  std::vector<int> frames_unseen_;
  std::vector<char> seen_ever_;
  std::vector<double> gate_;
  std::vector<Eigen::Vector3d> predicted_;
  std::vector<Eigen::Vector3d> last_markers_;       // at the last pose
  std::vector<std::vector<int>> candidate_labels_;  // per predictor
  std::vector<std::vector<uint8_t>> candidate_exchanged_;
  std::vector<int> labels_, refined_, saved_labels_;
  std::vector<double> saved_residual_;
  // Relabeling: the ICP's labels before the outlier test, the best labeling
  // found, each seed's search radius and every marker at the pose before.
  static constexpr int kMaxHandOvers = 4;  // per relabeling
  std::vector<int> icp_labels_, best_labels_;
  std::vector<double> best_residual_, seed_radius_;
  std::vector<Eigen::Vector3d> saved_markers_;
  std::vector<Eigen::Vector3d> saved_origins_;  // per link
  static constexpr uint8_t kNoSeed = 0, kNearSeed = 1, kReachSeed = 2;
  std::vector<uint8_t> seed_kind_;  // per marker
  Eigen::VectorXd best_q_;
  Eigen::VectorXd region_motion_;  // a relabeling's pose (-) the pose before
  MarkerIkStatus best_status_ = MarkerIkStatus::kTooFewMarkers;
  std::vector<uint8_t> region_;
  std::vector<std::vector<int>> link_neighbours_;  // per link: itself, parent, children
  std::vector<std::vector<int>> link_subtree_;     // per link: itself and every descendant
  std::vector<char> link_labeled_;
  // Per link, over its subtree: labeled, long hidden and weighted markers.
  std::vector<int> subtree_labeled_, subtree_hidden_long_, subtree_markers_;
  std::vector<int> link_weighted_markers_;  // per link: markers with weight > 0
  std::vector<char> link_seed_;             // links of the relabeling's seed markers
  std::vector<char> link_in_region_;        // ... and the links it relabels
  Eigen::VectorXd saved_q_;
  std::vector<uint8_t> exchanged_, fixed_, new_label_;
  std::vector<double> residual_;
  MarkerPositions targets_;
  // Per point.
  std::vector<uint8_t> taken_;
  // Poses.
  std::vector<Eigen::VectorXd> predicted_pose_;
  Eigen::VectorXd q_, prior_;
  std::vector<char> dof_observed_;
  Eigen::VectorXd rest_pose_, rest_prior_;
  MarkerIkSummary ik_summary_;
  // Running median of the frames' RMS residuals.
  static constexpr int kMedianWindow = 15;
  std::array<double, kMedianWindow> recent_rms_{}, sorted_rms_{};
  int num_recent_ = 0, next_recent_ = 0;
  double median_rms_ = 0;
  const Eigen::Vector3d* points_ = nullptr;
};

}  // namespace mc
