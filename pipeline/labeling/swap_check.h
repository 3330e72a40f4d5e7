#pragma once

// Swap check: two labeled markers whose points each lie within the other's
// gate are ambiguous for the assignment (a fast hand or foot predicted off by
// its markers' spacing), and with sparse markers on ball joints the IK can
// fit the swapped labels almost as well as the right ones, so a swap would
// persist. The joint space tells them apart: a swapped distal pair needs a
// jump of some joints (a hand folded back by ~180 degrees). For each
// ambiguous pair the labels are exchanged and the IK solved from the prior;
// when joints jump by more than jump_rad between the two solutions, both
// labelings are solved again with those joints pulled towards the model's
// rest pose instead of the prior (the prior may come from frames that held
// the swap, and redundant chains such as two ball joints under one hand
// marker drift far from rest either way), the rest of the body still
// towards the prior. The exchange is kept when its IK cost (marker_ik.h) is
// clearly lower. Where the fit shows a problem (a residual over a limit),
// two markers of one rigid link, and pairs ambiguous one way only, are tried
// the same way.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"
#include "pipeline/labeling/point_hash.h"

namespace mc {

struct SwapCheckOptions {
  // Labeled pairs ambiguous at the prediction (each one's point inside the
  // other's gate) are tried when the exchange costs at most this much more
  // (normalised assignment cost, assignment.h). 0: no swap check. 2: any
  // pair within each other's gates (measured: 0.5-1.5 left a 20-marker hand
  // swapped on CMU 131_01).
  double max_extra_cost = 2.0;
  // An exchange is kept when its IK cost is below this fraction of the
  // current labels' cost (both judged with the same prior).
  double keep_below_fraction = 0.8;
  // A joint turning more than this between the two solutions is judged by
  // its distance from rest.
  double jump_rad = 0.3;
  // Two labeled markers of one link are tried when either one's residual
  // exceeds this fraction of the tracker's outlier limit (a swap there
  // leaves residuals of the markers' spacing; the verify step would drop
  // one and the other could stay on the wrong point).
  double link_residual_fraction = 0.5;
  // Pairs tried per call at most (the most ambiguous first), up to
  // SwapChecker::kMaxPairs.
  int max_pairs = 4;
  // ... and, besides those, pairs found by a residual (swap_check.h).
  int max_residual_pairs = 2;
  // An exchange kept that moves a marker with two more labeled markers on
  // its link is undone when the labeled markers' RMS residual then rises
  // more than this factor: the link's rigid fit told the labelings apart.
  double undo_rms_rise = 2.0;
  // (Validated with TrackerOptions, as its `swap`.)
};

// Buffers sized once for a model: no allocation per call.
class SwapChecker {
 public:
  static constexpr int kMaxPairs = 16;
  explicit SwapChecker(const Model& model);

  // Candidate pairs from predicted marker positions and gates: both markers
  // labeled (point_of_marker >= 0), on different links, each one's point within the other's
  // gate, and the exchange costs at most `max_extra_cost` more than the
  // current labels in the assignment's normalised cost (distance^2 / gate^2
  // summed over the two).
  // With residual_m (the current solve's residual per marker, NaN when
  // unlabeled), also pairs where either residual exceeds link_residual_m:
  // two labeled markers of one link (a rigid link cannot fit two of its
  // markers exchanged, so the swap shows there), and markers on different
  // links with one point within the other's gate (one way only), their
  // points closer than 12 cm (farther ones, a pelvis's, are not confused,
  // and calibrated real data often fit them poorly). The
  // ambiguous pairs come first, then these, each cheapest exchange first
  // (Resolve tries each kind within its own budget).
  // Returns how many.
  int FindPairs(const Eigen::Vector3d* predicted, const double* gate_m, const int* point_of_marker,
                const Eigen::Vector3d* points, double max_extra_cost,
                const double* residual_m = nullptr,
                double link_residual_m = std::numeric_limits<double>::infinity());

  // Tries the pairs FindPairs found. point_of_marker, targets and *q hold
  // the current labeling, its IK targets and solved pose, current_cost its
  // IK cost with the prior `prior`; solves run on `workspace` (whose
  // kinematics are then stale). Returns the number of exchanges kept, with
  // labels, targets and *q updated (the caller solves again with its own
  // workspace); *exchanged marks their markers (M flags, only set).
  int Resolve(const Model& model, const MarkerIkOptions& ik, const SwapCheckOptions& options,
              const Eigen::Vector3d* points, const Eigen::VectorXd& prior, double current_cost,
              int* point_of_marker, MarkerPositions* targets, Eigen::VectorXd* q,
              MarkerIkWorkspace* workspace, uint8_t* exchanged);

  int num_pairs() const { return num_pairs_; }
  const std::pair<int, int>& pair(int i) const { return pairs_[i].markers; }

 private:
  // prior_near_rest_ = prior with the joints that turn more than jump_rad
  // between a and b set to rest; false when none does.
  bool PriorNearRest(const Model& model, const SwapCheckOptions& options,
                     const Eigen::VectorXd& prior, const Eigen::VectorXd& a,
                     const Eigen::VectorXd& b);
  void SetTargets(const Eigen::Vector3d* points, const int* point_of_marker, int a, int b,
                  MarkerPositions* targets) const;

  struct Pair {
    bool by_residual;   // found by a residual over the limit (sorted after the others)
    double extra_cost;  // the exchange's extra assignment cost (sorted, cheapest first)
    std::pair<int, int> markers;
  };
  std::vector<Pair> pairs_;
  std::vector<int> marker_link_;
  // FindPairs: per marker, its point and whether it fits poorly; the
  // poorly fitting markers; a marker's partners near it.
  std::vector<Eigen::Vector3d> labeled_point_;
  std::vector<uint8_t> fit_poor_;
  std::vector<int> poor_markers_, near_markers_;
  PointHash labeled_hash_;
  // Pairs found by a residual: their points closer than this.
  static constexpr double kMaxResidualPairDistanceM = 0.12;
  int num_markers_ = 0;
  int num_pairs_ = 0;
  int kept_markers_[2 * kMaxPairs] = {};
  int num_kept_markers_ = 0;
  Eigen::VectorXd trial_q_, current_q_, rest_, jump_, prior_near_rest_;
  MarkerIkSummary summary_;
};

}  // namespace mc
