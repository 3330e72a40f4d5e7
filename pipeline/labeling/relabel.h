#pragma once

// Neighbourhood relabeling, the tracking loop's last resort (tracker.h): an
// unlabeled marker with a point left near its solved position (a seed) says
// that its neighbourhood may be labeled wrong or held at a stale pose. The
// region (the seed's link, its parent and children, and the whole subtree
// below its nearest ancestor link with a labeled marker: a limb that was
// hidden) is labeled again by several strategies, each judged by KeepBest:
// more markers labeled than before, every labeled residual within the
// outlier limit. In the order they run:
//   Icp               the region released and labeled again around the
//                     solved pose, ICP-style with gates shrinking from the
//                     seeds' radius;
//   LinkPairExchanges a labeled pair on a seed's link exchanged (a swap that
//                     keeps the seed out), when the ICP kept nothing;
//   HandOvers         a point the ICP gave one marker of a hidden chain
//                     handed to a marker it left unlabeled on that chain;
//   ReachTries        a free point the hidden chain could reach from its
//                     labeled parent given to one of its markers (a fast
//                     limb that left its gates), when nothing was kept;
//   FromRest          the region's links started again from the model's
//                     rest pose, when still nothing was kept.
// Begin finds the seeds and saves the frame; Finish keeps the best labeling
// or restores the frame as it was. Run does it all.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"
#include "pipeline/labeling/assignment.h"
#include "pipeline/labeling/frame_fit.h"

namespace mc {

// The tracker's settings the relabeling uses (TrackerOptions, tracker.h).
struct RelabelOptions {
  // A seed: a free point within this distance of an unlabeled marker's
  // solved position (plus gap_gate_growth_m per frame unseen, up to twice
  // this); the ICP's gates shrink from there.
  double relabel_gate_m = 0.25;
  double gate_m = 0.05;      // the tracking gate: the smallest ICP gate
  double max_gate_m = 0.15;  // the widest tracking gate (reach tries' completion)
  double gap_gate_growth_m = 0.01;
  int max_outlier_drops = 4;
};

// The frame a relabeling works on.
struct RelabelFrame {
  const Eigen::Vector3d* points = nullptr;
  int num_points = 0;
  double limit_m = 0;                  // the outlier limit on a labeled residual
  const int* frames_unseen = nullptr;  // per marker: frames since it was last labeled
  // Per point: taken by a label; per marker: not to relabel (labeled, or
  // without weight). Both as the tracker left them before the relabeling.
  const uint8_t* taken = nullptr;
  const uint8_t* fixed = nullptr;
  const Eigen::VectorXd* prior = nullptr;  // the frame's IK prior
};

// Buffers sized once for a model: no allocation per call.
class Relabeler {
 public:
  Relabeler(const Model& model, const RelabelOptions& options, int max_points);
  // input_ points into its own buffers: a copy would label from the original's.
  Relabeler(const Relabeler&) = delete;
  Relabeler& operator=(const Relabeler&) = delete;

  // Relabels around every seed of `frame` in *fit. Returns true when a
  // labeling was kept (*fit holds it; exchanged[m] set for markers that
  // moved to another point, new_label[m] set, or cleared, for markers
  // labeled now that were not); else *fit is as it was.
  bool Run(const RelabelFrame& frame, FrameFit* fit, uint8_t* exchanged, uint8_t* new_label);

  // The steps of Run, public for tests. Begin returns false when there is no
  // seed (then nothing else may be called). Each strategy returns whether
  // KeepBest kept one of its labelings; Finish(kept) applies the best or
  // restores the frame.
  bool Begin(const RelabelFrame& frame, FrameFit* fit);
  bool reach_only() const { return reach_only_; }  // only reach seeds: ICP skipped
  bool Icp();
  bool LinkPairExchanges();
  // icp_labels: the ICP's labels before its outlier test (Run passes Icp's).
  bool HandOvers(const std::vector<int>& icp_labels);
  bool ReachTries();
  bool FromRest();
  // The labeling in *fit is the best so far when it labels more markers
  // than the best before, all within the limit (or as many, with
  // ties_by_motion_, turning the region's joints less); then it is saved.
  bool KeepBest();
  void Finish(bool kept, uint8_t* exchanged, uint8_t* new_label);

  // Per marker: in the region being relabeled.
  const std::vector<uint8_t>& region() const { return region_; }

 private:
  static constexpr double kReachToleranceM = 0.02;
  static constexpr int kMaxReachTries = 6;  // per relabeling
  static constexpr int kMaxHandOvers = 4;   // per relabeling
  static constexpr uint8_t kNoSeed = 0, kNearSeed = 1, kReachSeed = 2;

  // Marks the region's markers free (the others fixed and their points
  // taken); release: unlabels them first.
  void FreeRegion(bool release);
  // Labels the region's free markers within `gate` around the solved pose
  // (exact assignment), then solves towards `prior`.
  void LabelRegionAroundSolvedPose(double gate, const Eigen::VectorXd& prior);
  // The ICP: the region labeled again with shrinking gates.
  void RelabelRegion(const Eigen::VectorXd& prior);
  // Solves the labels in *fit_ from the pose before, labels the region's
  // unlabeled markers around it, drops outliers and calls KeepBest.
  bool SolveAndCompleteRegion(double completion_gate);
  // The squared turn of the region's joints from the pose before.
  double RegionMotion();
  // Whether one link is the other or one of its ancestors.
  bool OnOneChain(int link_a, int link_b) const;
  // Whether the markers on `link` and its ancestors up to the nearest one
  // with a labeled marker give more coordinates (3 each) than those links
  // have DOF.
  bool HiddenChainOverdetermined(int link) const;
  // Whether marker m, on a link without labeled markers below a labeled
  // ancestor, could reach `point` by turning the rotational joints between
  // (at the pose before; within max(limit, kReachToleranceM)).
  bool WithinReach(int m, const Eigen::Vector3d& point) const;
  bool IsSavedLabel(int point) const;

  const Model& model_;
  RelabelOptions options_;
  LabelAssigner assigner_;
  // Per model.
  std::vector<std::vector<int>> link_neighbours_;  // per link: itself, parent, children
  std::vector<std::vector<int>> link_subtree_;     // per link: itself and every descendant
  std::vector<int> link_weighted_markers_;         // per link: markers with weight > 0
  Eigen::VectorXd rest_pose_;
  // The frame (Begin).
  RelabelFrame frame_;
  FrameFit* fit_ = nullptr;
  bool reach_only_ = false;
  double start_gate_ = 0;
  int old_labeled_ = 0;
  // Per link: with a labeled marker; of a seed marker; in the region.
  std::vector<char> link_labeled_, link_seed_, link_in_region_;
  // Per marker: in the region, seed kind, seed radius.
  std::vector<uint8_t> region_, seed_kind_;
  std::vector<double> seed_radius_;
  // The frame before: labels, residuals, pose, status, markers, link origins.
  std::vector<int> saved_labels_;
  std::vector<double> saved_residual_;
  Eigen::VectorXd saved_q_;
  MarkerIkStatus saved_status_ = MarkerIkStatus::kTooFewMarkers;
  std::vector<Eigen::Vector3d> saved_markers_, saved_origins_;
  // The ICP's labels before its outlier test (HandOvers).
  std::vector<int> icp_labels_;
  // The best labeling so far (KeepBest).
  int best_labeled_ = 0;
  bool ties_by_motion_ = false;
  double best_motion_ = std::numeric_limits<double>::infinity();
  std::vector<int> best_labels_;
  std::vector<double> best_residual_;
  Eigen::VectorXd best_q_;
  MarkerIkStatus best_status_ = MarkerIkStatus::kTooFewMarkers;
  // The assignment's input buffers.
  std::vector<Eigen::Vector3d> predicted_;
  std::vector<double> gate_;
  std::vector<uint8_t> taken_, fixed_;
  AssignmentInput input_;
  Eigen::VectorXd region_motion_, rest_prior_;
};

}  // namespace mc
