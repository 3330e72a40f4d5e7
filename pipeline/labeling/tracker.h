#pragma once

// The seed paper's tracking loop for one subject, frame by frame (Step; each
// phase is one private method, named in brackets):
//   predict  every predictor of the set (polynomials of order K through the
//            last F poses, predictor.h) gives a pose; forward kinematics
//            gives its markers;
//   label    each prediction is labeled (assignment.h) and the one with the
//            lowest assignment cost wins ("multiple motion prediction")
//            [PredictAndLabel];
//   solve    marker IK (core/kinematics) on the labeled markers, warm-started
//            at the winning prediction and pulled towards it; then labeled
//            again around the solved pose and solved again while the labels
//            change [SolveAndRefine];
//   swaps    ambiguous labeled pairs tried exchanged (swap_check.h) [CheckSwaps];
//   clusters a rigid link with its markers turned as a whole (a foot, the
//            head) relabeled by its shape-preserving permutations, kept on
//            the whole-body IK (cluster_check.h) [CheckTurnedClusters];
//   verify   a labeled marker whose residual exceeds the outlier limit (a
//            multiple of the running median RMS residual) is a likely swap
//            or ghost: the worst is unlabeled and the pose solved again
//            [FrameFit::DropOutliers];
//   extend   markers still unlabeled are matched to the points left over
//            around the solved pose (re-acquisition), and kept only if the
//            solve that includes them leaves their residual under the limit;
//            where a point is still left near an unlabeled marker, its
//            neighbourhood is labeled again (relabel.h) [Extend];
//   output   unseen DOF held, the running median, the frame's labels and
//            the per-marker state [HoldUnseenDofAndUpdateMedian, Output].
// The frame's labels and pose live in a FrameFit (frame_fit.h).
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
#include "core/util/statistics.h"
#include "pipeline/labeling/assignment.h"
#include "pipeline/labeling/cluster_check.h"
#include "pipeline/labeling/frame_fit.h"
#include "pipeline/labeling/predictor.h"
#include "pipeline/labeling/relabel.h"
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
  // The swap check (swap_check.h); swap.max_extra_cost 0: none.
  SwapCheckOptions swap;
  // The turned-cluster check (cluster_check.h); cluster.max_turn_rad 0: none.
  ClusterCheckOptions cluster;
  // Lost: fewer labeled markers than max(ik.min_markers, lost_fraction x
  // markers) for lost_frames frames in a row.
  double lost_fraction = 0.25;
  int lost_frames = 8;
  MarkerIkOptions ik = DefaultIkOptions();
  // Decoys (formats/subject/model_file.h: points that move rigidly with a
  // link but are no marker): each takes a slot of its own in every
  // assignment, gated like its link's markers, so that no marker takes its
  // point; their labels are dropped after each assignment.
  std::vector<Marker> decoys;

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
  int num_dropped = 0;          // unlabeled by the outlier test
  int num_reacquired = 0;       // labeled after a gap
  int num_exchanged = 0;        // labels not on the marker's nearest point
  int num_relabeled = 0;        // neighbourhood relabelings kept
  int num_swaps_fixed = 0;      // label pairs exchanged by the swap check
  int num_clusters_fixed = 0;   // turned clusters relabeled (cluster_check.h)
  int cluster_fixed_link = -1;  // the link of the last one, -1 none
  int predictor = -1;           // index of the winning predictor
  double cost = 0;              // its assignment cost (normalised, see assignment.h)
  double rms_residual_m = 0;    // of the labeled markers after the solve; NaN none
  int ik_iterations = 0;
  bool lost = false;  // tracking lost with this frame (the caller re-initialises)
};

// Seconds spent in each phase of Tracker::Step, summed since ResetTimings
// (for benchmarks: bench/label_bench).
struct TrackerTimings {
  double predict_label = 0;  // predictions, their FK and assignments
  double solve_refine = 0;   // the solve and the refine rounds
  double swaps = 0;          // the swap check
  double verify = 0;         // the outlier test
  double extend = 0;         // re-acquisition and the neighbourhood relabeling
  double output = 0;         // unseen DOF held, median, outputs, history
  int64_t frames = 0;
  double total() const { return predict_label + solve_refine + swaps + verify + extend + output; }
};

class Tracker {
 public:
  // max_points: the largest frame's point count (buffers are sized once).
  Tracker(const Model& model, const TrackerOptions& options, int max_points);
  // Its members hold pointers into its own buffers.
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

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

  const TrackerTimings& timings() const { return timings_; }
  void ResetTimings() { timings_ = TrackerTimings(); }

 private:
  // The phases of Step, in order.
  // Predicts with every predictor and labels each prediction; the cheapest
  // labeling wins (into fit_, exchanged_); returns its predictor.
  int PredictAndLabel(const Eigen::Vector3d* points, int num_points, TrackStep* step);
  // Solves the winning labels, then labels again around the solved pose
  // and solves again while the labels change (refine_rounds).
  void SolveAndRefine(const Eigen::Vector3d* points, int num_points,
                      const Eigen::VectorXd& predicted_pose);
  // The swap check around the winning prediction.
  void CheckSwaps(const Eigen::Vector3d* points, const Eigen::VectorXd& predicted_pose,
                  TrackStep* step);
  // Turned clusters relabeled where the whole-body IK keeps it.
  void CheckTurnedClusters(const Eigen::Vector3d* points, TrackStep* step);
  // Re-acquisition and the neighbourhood relabeling.
  void Extend(const Eigen::Vector3d* points, int num_points, double limit, TrackStep* step);
  // The DOF no labeled marker sees keep their last value; the frame's RMS
  // residual joins the running median.
  void HoldUnseenDofAndUpdateMedian(TrackStep* step);
  // Writes the frame's labels and advances the per-marker state, the history
  // and the lost count.
  void Output(double limit, const FrameLabelsView& out, TrackStep* step);

  // Labels fit_'s markers not fixed_ (taken_ points excluded when
  // use_taken) around predicted_ within gate_; optionally the exchanged
  // flags. The assignment input every phase shares. `pose` (the pose of
  // predicted_) places the decoys, whose slots join the markers' there.
  AssignmentResult Assign(const KinematicsData& pose, const Eigen::Vector3d* points, int num_points,
                          bool use_taken, int* labels, uint8_t* exchanged = nullptr);
  // Marks the points of labeled markers taken and the labeled or weightless
  // markers fixed; returns how many weighted markers are unlabeled.
  int MarkTaken(int num_points);
  // Marker m's gate around a prediction that moved it speed_m since the
  // last frame: the base gate, wider after a gap and for a fast marker; 0
  // for markers without weight (they never label).
  double Gate(int m, double speed_m) const;
  double PredictionGate(int m, const Eigen::Vector3d& predicted) const {
    return Gate(m, (predicted - last_markers_[m]).norm());
  }
  // A ball joint whose subtree has several markers but one labeled now, the
  // others hidden for kLongHiddenFrames or more (an upper arm's elbow marker
  // while the forearm is hidden) leaves its twist free, and the prediction
  // extrapolates it without end: such joints start from and are pulled
  // towards their last value instead (prior_).
  void HoldThinlySeenBallJoints();
  static constexpr int kLongHiddenFrames = 10;
  int DropOutliers(double limit) {
    return fit_.DropOutliers(limit, options_.max_outlier_drops, prior_);
  }

  const Model& model_;
  TrackerOptions options_;
  std::vector<std::vector<double>> weights_;
  PoseHistory history_;
  KinematicsData fk_;
  FrameFit fit_;
  LabelAssigner assigner_;
  SwapChecker swap_checker_;
  ClusterChecker cluster_checker_;
  Eigen::VectorXd rest_, cluster_prior_;
  Relabeler relabeler_;
  MarkerIkWorkspace swap_workspace_;
  std::vector<Eigen::Vector3d> swap_predicted_;
  std::vector<double> swap_gate_;
  // The labels and pose before the swap check.
  std::vector<int> labels_before_swap_;
  std::vector<uint8_t> exchanged_before_swap_;
  Eigen::VectorXd q_before_swap_;
  bool tracking_ = false;
  int lost_count_ = 0;
  // Per marker.
  std::vector<int> frames_unseen_;
  // Frames the marker's own position has been uncertain: unseen while its
  // link was not placed by kPlacingMarkers other labeled markers (three
  // points fix a rigid link; two leave a turn about their line, which the
  // root's pelvis markers of a sparse set showed). The gap widens the gate
  // by these only: a marker on a placed link is predicted as well as its
  // labeled neighbours, and a widened gate let it take a close neighbour's
  // point (nick_freeform's toe markers, 26 mm apart).
  std::vector<int> frames_unplaced_;
  static constexpr int kPlacingMarkers = 3;
  std::vector<char> seen_ever_;
  std::vector<double> gate_;
  std::vector<Eigen::Vector3d> predicted_;
  // The assignment's slots with the decoys' after the markers' (empty
  // without decoys), and the widest gate of each link's markers.
  std::vector<Eigen::Vector3d> slot_predicted_;
  std::vector<double> slot_gate_, link_gate_;
  std::vector<int> slot_labels_;
  std::vector<uint8_t> slot_exchanged_, slot_fixed_;
  // Per decoy: the point it took in the last assignment (-1: none).
  std::vector<int> decoy_points_;
  std::vector<Eigen::Vector3d> last_markers_;       // at the last pose
  std::vector<std::vector<int>> candidate_labels_;  // per predictor
  std::vector<std::vector<uint8_t>> candidate_exchanged_;
  std::vector<int> refined_;
  std::vector<uint8_t> exchanged_, fixed_, new_label_;
  // Per link, over its subtree: labeled, long hidden and weighted markers.
  std::vector<int> subtree_labeled_, subtree_hidden_long_, subtree_markers_;
  // Per link: its labeled markers this frame.
  std::vector<int> link_labeled_;
  // Per point.
  std::vector<uint8_t> taken_;
  // Poses.
  std::vector<Eigen::VectorXd> predicted_pose_;
  Eigen::VectorXd prior_;
  std::vector<char> dof_observed_;
  // Running median of the frames' RMS residuals.
  static constexpr int kMedianWindow = 15;
  RunningMedian<kMedianWindow> recent_rms_;
  double median_rms_ = 0;
  TrackerTimings timings_;
};

}  // namespace mc
