#include "pipeline/labeling/tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/util/error.h"
#include "formats/stage/labels_file.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void Require(bool ok, const char* field, const std::string& rule) {
  if (!ok) throw std::invalid_argument(std::string("TrackerOptions::") + field + " " + rule);
}

int MaxHistory(const std::vector<PredictorSpec>& specs) {
  int history = 1;
  for (const PredictorSpec& s : specs) history = std::max(history, s.history);
  return history;
}

}  // namespace

void TrackerOptions::Validate() const {
  Require(!predictors.empty(), "predictors", "must name at least one predictor");
  for (const PredictorSpec& s : predictors) {
    Require(s.order >= 0 && s.order <= 4, "predictors", "orders must be 0..4 (" + s.Name() + ")");
    Require(s.history >= s.order + 1 && s.history <= 32, "predictors",
            "need K + 1 <= F <= 32 (" + s.Name() + ")");
  }
  Require(gate_m > 0 && std::isfinite(gate_m), "gate_m", "must be > 0");
  Require(gap_gate_growth_m >= 0 && std::isfinite(gap_gate_growth_m), "gap_gate_growth_m",
          "must be >= 0");
  Require(speed_gate_fraction >= 0 && std::isfinite(speed_gate_fraction), "speed_gate_fraction",
          "must be >= 0");
  Require(max_gate_m >= gate_m && std::isfinite(max_gate_m), "max_gate_m", "must be >= gate_m");
  Require(outlier_min_m > 0 && std::isfinite(outlier_min_m), "outlier_min_m", "must be > 0");
  Require(outlier_ratio >= 1 && std::isfinite(outlier_ratio), "outlier_ratio", "must be >= 1");
  Require(max_outlier_drops >= 0, "max_outlier_drops", "must be >= 0");
  Require(refine_rounds >= 0, "refine_rounds", "must be >= 0");
  Require(relabel_gate_m >= 0 && std::isfinite(relabel_gate_m), "relabel_gate_m", "must be >= 0");
  Require(swap_extra_cost >= 0 && std::isfinite(swap_extra_cost), "swap_extra_cost",
          "must be >= 0");
  Require(swap.keep_below_fraction > 0 && swap.keep_below_fraction <= 1, "swap.keep_below_fraction",
          "must be in (0, 1]");
  Require(swap.link_residual_fraction > 0, "swap.link_residual_fraction", "must be > 0");
  Require(swap.max_residual_pairs >= 0 && swap.max_residual_pairs <= SwapChecker::kMaxPairs,
          "swap.max_residual_pairs",
          "must be in [0, " + std::to_string(SwapChecker::kMaxPairs) + "]");
  Require(swap.max_pairs >= 0 && swap.max_pairs <= SwapChecker::kMaxPairs, "swap.max_pairs",
          "must be in [0, " + std::to_string(SwapChecker::kMaxPairs) + "]");
  Require(lost_fraction >= 0 && lost_fraction <= 1, "lost_fraction", "must be in [0, 1]");
  Require(lost_frames >= 1, "lost_frames", "must be >= 1");
  ik.Validate();
}

Tracker::Tracker(const Model& model, const TrackerOptions& options, int max_points)
    : model_(model),
      options_(options),
      history_(model, MaxHistory(options.predictors)),
      fk_(model),
      ik_workspace_(model),
      swap_checker_(model),
      swap_workspace_(model),
      swap_predicted_(model.num_markers()),
      swap_gate_(model.num_markers(), 0),
      frames_unseen_(model.num_markers(), 0),
      seen_ever_(model.num_markers(), 0),
      gate_(model.num_markers(), 0),
      predicted_(model.num_markers()),
      last_markers_(model.num_markers(), Eigen::Vector3d::Zero()),
      candidate_labels_(options.predictors.size(), std::vector<int>(model.num_markers(), -1)),
      candidate_exchanged_(options.predictors.size(), std::vector<uint8_t>(model.num_markers(), 0)),
      labels_(model.num_markers(), -1),
      refined_(model.num_markers(), -1),
      saved_labels_(model.num_markers(), -1),
      saved_residual_(model.num_markers(), kNaN),
      labels_before_swap_(model.num_markers(), -1),
      exchanged_before_swap_(model.num_markers(), 0),
      icp_labels_(model.num_markers(), -1),
      best_labels_(model.num_markers(), -1),
      best_residual_(model.num_markers(), kNaN),
      seed_radius_(model.num_markers(), 0),
      saved_markers_(model.num_markers(), Eigen::Vector3d::Zero()),
      saved_origins_(model.num_links(), Eigen::Vector3d::Zero()),
      seed_kind_(model.num_markers(), 0),
      region_(model.num_markers(), 0),
      saved_q_(model.num_dof()),
      best_q_(model.num_dof()),
      region_motion_(model.num_dof()),
      exchanged_(model.num_markers(), 0),
      fixed_(model.num_markers(), 0),
      new_label_(model.num_markers(), 0),
      residual_(model.num_markers(), kNaN),
      targets_(model.num_markers(), 3),
      taken_(std::max(1, max_points), 0),
      predicted_pose_(options.predictors.size(), Eigen::VectorXd::Zero(model.num_dof())),
      q_(model.num_dof()),
      prior_(model.num_dof()),
      dof_observed_(model.num_dof(), 0),
      rest_pose_(model.DefaultPose()),
      rest_prior_(model.num_dof()) {
  options_.Validate();
  for (const PredictorSpec& s : options_.predictors) {
    weights_.push_back(PolynomialExtrapolationWeights(s.order, s.history));
  }
  assigner_.Reserve(model.num_markers(), max_points);
  link_neighbours_.resize(model.num_links());
  for (int l = 0; l < model.num_links(); ++l) {
    link_neighbours_[l].push_back(l);
    if (model.link(l).parent >= 0) link_neighbours_[l].push_back(model.link(l).parent);
    for (int c : model.Children(l)) link_neighbours_[l].push_back(c);
  }
  // Parents come before children: every link joins its ancestors' subtrees.
  link_subtree_.resize(model.num_links());
  for (int l = 0; l < model.num_links(); ++l) {
    for (int a = l; a >= 0; a = model.link(a).parent) link_subtree_[a].push_back(l);
  }
  link_labeled_.assign(model.num_links(), 0);
  subtree_labeled_.assign(model.num_links(), 0);
  subtree_hidden_long_.assign(model.num_links(), 0);
  subtree_markers_.assign(model.num_links(), 0);
  for (int m = 0; m < model.num_markers(); ++m) {
    if (!(model.marker(m).weight > 0)) continue;
    for (int l = model.marker(m).link; l >= 0; l = model.link(l).parent) ++subtree_markers_[l];
  }
  link_weighted_markers_.assign(model.num_links(), 0);
  for (int m = 0; m < model.num_markers(); ++m) {
    if (model.marker(m).weight > 0) ++link_weighted_markers_[model.marker(m).link];
  }
  link_seed_.assign(model.num_links(), 0);
  link_in_region_.assign(model.num_links(), 0);
}

void Tracker::Start(const Eigen::VectorXd& q) { Start(std::vector<Eigen::VectorXd>{q}); }

void Tracker::Start(const std::vector<Eigen::VectorXd>& poses) {
  MC_CHECK(!poses.empty());
  history_.Clear();
  for (const Eigen::VectorXd& q : poses) history_.Push(q);
  ForwardKinematics(model_, history_.Get(0), &fk_);
  last_markers_ = fk_.marker_in_world;
  tracking_ = true;
  lost_count_ = 0;
  std::fill(frames_unseen_.begin(), frames_unseen_.end(), 0);
  num_recent_ = next_recent_ = 0;
  median_rms_ = 0;
}

double Tracker::OutlierLimit() const {
  return std::max(options_.outlier_min_m, options_.outlier_ratio * median_rms_);
}

void Tracker::Solve(const Eigen::VectorXd& prior, TrackStep* step) {
  SolveMarkerIk(model_, options_.ik, targets_, prior, &q_, &ik_workspace_, &ik_summary_);
  step->ik_iterations += ik_summary_.iterations;
  ComputeResiduals();
}

const KinematicsData& Tracker::SolvedKinematics() {
  // Every marker, also those the solve left out (their links are stale in
  // the IK workspace).
  ForwardKinematics(model_, q_, &fk_);
  return fk_;
}

void Tracker::ComputeResiduals() {
  // The workspace holds forward kinematics at q_ for the links of present
  // markers (the solver skips the others).
  const KinematicsData& fk = ik_workspace_.kinematics();
  for (int m = 0; m < model_.num_markers(); ++m) {
    residual_[m] =
        labels_[m] >= 0 ? (fk.marker_in_world[m] - targets_.row(m).transpose()).norm() : kNaN;
  }
}

void Tracker::SetTargets(const Eigen::Vector3d* points) {
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels_[m] >= 0) {
      targets_.row(m) = points[labels_[m]].transpose();
    } else {
      targets_.row(m).setConstant(kNaN);
    }
  }
}

int Tracker::DropOutliers(double limit, TrackStep* step) {
  int dropped = 0;
  for (; dropped < options_.max_outlier_drops; ++dropped) {
    int worst = -1;
    double worst_r = limit;
    for (int m = 0; m < model_.num_markers(); ++m) {
      if (labels_[m] >= 0 && residual_[m] > worst_r) worst_r = residual_[m], worst = m;
    }
    if (worst < 0) break;
    labels_[worst] = -1;
    targets_.row(worst).setConstant(kNaN);
    Solve(prior_, step);
  }
  return dropped;
}

double Tracker::PredictionGate(int m, const Eigen::Vector3d& predicted) const {
  if (!(model_.marker(m).weight > 0)) return 0.0;
  return std::min(options_.max_gate_m,
                  options_.gate_m + options_.gap_gate_growth_m * frames_unseen_[m] +
                      options_.speed_gate_fraction * (predicted - last_markers_[m]).norm());
}

void Tracker::CheckSwaps(const Eigen::Vector3d* points, const Eigen::VectorXd& predicted_pose,
                         TrackStep* step) {
  const int M = model_.num_markers();
  ForwardKinematics(model_, predicted_pose, &fk_);
  for (int m = 0; m < M; ++m) {
    swap_predicted_[m] = fk_.marker_in_world[m];
    swap_gate_[m] = PredictionGate(m, swap_predicted_[m]);
  }
  if (swap_checker_.FindPairs(swap_predicted_.data(), swap_gate_.data(), labels_.data(), points,
                              options_.swap_extra_cost, residual_.data(),
                              options_.swap.link_residual_fraction * OutlierLimit()) == 0) {
    return;
  }
  saved_q_ = q_;
  std::copy(labels_.begin(), labels_.end(), labels_before_swap_.begin());
  std::copy(exchanged_.begin(), exchanged_.end(), exchanged_before_swap_.begin());
  const double rms_before = LabeledRmsResidual();
  const int kept = swap_checker_.Resolve(model_, options_.ik, options_.swap, points, prior_,
                                         ik_summary_.final_cost, labels_.data(), &targets_, &q_,
                                         &swap_workspace_, exchanged_.data());
  if (kept == 0) return;
  Solve(prior_, step);
  // The check is for pairs the IK fits either way. A marker with two more
  // labeled markers on its link is held by that link's rigid fit: when the
  // exchange moves one and the markers then fit clearly worse, the fit has
  // told the labelings apart (seen: a wrist marker 2-3 cm from a finger
  // marker, exchanged on a 0.8 cost ratio of the near-rest solves while the
  // RMS residual rose from 0.2-0.3 mm to 1.4-2.4 mm), so it is undone.
  if (LabeledRmsResidual() > kSwapResidualRise * rms_before) {
    bool rigid = false;
    for (int m = 0; m < M && !rigid; ++m) {
      if (labels_[m] == labels_before_swap_[m]) continue;
      int mates = 0;
      for (int k = 0; k < M; ++k) {
        mates += k != m && labels_[k] >= 0 && model_.marker(k).link == model_.marker(m).link;
      }
      rigid = mates >= 2;
    }
    if (rigid) {
      std::copy(labels_before_swap_.begin(), labels_before_swap_.end(), labels_.begin());
      std::copy(exchanged_before_swap_.begin(), exchanged_before_swap_.end(), exchanged_.begin());
      SetTargets(points);
      q_ = saved_q_;
      Solve(prior_, step);
      return;
    }
  }
  step->num_swaps_fixed += kept;
  // The joints the exchange turned were wrong in the history too: hold them
  // there, or the predictors would extrapolate the jump.
  for (int l = 0; l < model_.num_links(); ++l) {
    const Link& link = model_.link(l);
    if (link.num_dof == 0) continue;
    const double jump =
        (q_.segment(link.first_dof, link.num_dof) - saved_q_.segment(link.first_dof, link.num_dof))
            .cwiseAbs()
            .maxCoeff();
    if (jump > options_.swap.jump_rad) history_.Hold(link.first_dof, link.num_dof, q_);
  }
}

void Tracker::RelabelNeighbourhoods(const Eigen::Vector3d* points, int num_points, double limit,
                                    TrackStep* step) {
  const int M = model_.num_markers();
  // Seeds: unlabeled markers with a free point near their solved position.
  std::fill(region_.begin(), region_.end(), 0);
  std::fill(link_labeled_.begin(), link_labeled_.end(), 0);
  std::fill(link_seed_.begin(), link_seed_.end(), 0);
  std::fill(link_in_region_.begin(), link_in_region_.end(), 0);
  for (int m = 0; m < M; ++m) {
    if (labels_[m] >= 0) link_labeled_[model_.marker(m).link] = 1;
  }
  bool any = false, any_reach = false;
  double start_gate = options_.relabel_gate_m;
  {
    const KinematicsData& fk = SolvedKinematics();
    std::copy(fk.marker_in_world.begin(), fk.marker_in_world.end(), saved_markers_.begin());
    std::copy(fk.link_origin_in_world.begin(), fk.link_origin_in_world.end(),
              saved_origins_.begin());
    for (int m = 0; m < M; ++m) {
      if (fixed_[m]) continue;
      const double radius =
          std::min(2 * options_.relabel_gate_m,
                   options_.relabel_gate_m + options_.gap_gate_growth_m * frames_unseen_[m]);
      seed_radius_[m] = radius;
      const double r2 = radius * radius;
      seed_kind_[m] = kNoSeed;
      for (int p = 0; p < num_points && seed_kind_[m] == kNoSeed; ++p) {
        if (!taken_[p] && (points[p] - fk.marker_in_world[m]).squaredNorm() < r2) {
          seed_kind_[m] = kNearSeed;
        }
      }
      // A fast limb held at its last pose can be farther than that from its
      // points; one it could reach makes it a seed for the reach tries only.
      for (int p = 0; p < num_points && seed_kind_[m] == kNoSeed; ++p) {
        if (!taken_[p] && WithinReach(m, points[p], limit)) seed_kind_[m] = kReachSeed;
      }
      any = any || seed_kind_[m] == kNearSeed;
      any_reach = any_reach || seed_kind_[m] == kReachSeed;
    }
  }
  if (!any && !any_reach) return;
  // The near seeds' regions, or where there are none, the reach seeds'.
  const uint8_t kind = any ? kNearSeed : kReachSeed;
  for (int m = 0; m < M; ++m) {
    if (fixed_[m] || seed_kind_[m] != kind) continue;
    start_gate = std::max(start_gate, seed_radius_[m]);
    const int link = model_.marker(m).link;
    link_seed_[link] = 1;
    auto add_link = [&](int l) {
      for (int k = 0; k < M; ++k) {
        if (model_.marker(k).link == l && model_.marker(k).weight > 0) region_[k] = 1;
      }
      link_in_region_[l] = 1;
    };
    for (int l : link_neighbours_[link]) add_link(l);
    int top = link;
    while (!link_labeled_[top] && model_.link(top).parent >= 0) top = model_.link(top).parent;
    if (top != link) {
      for (int l : link_subtree_[top]) add_link(l);
    }
  }
  int old_labeled = 0;
  for (int m = 0; m < M; ++m) old_labeled += labels_[m] >= 0 ? 1 : 0;
  std::copy(labels_.begin(), labels_.end(), saved_labels_.begin());
  std::copy(residual_.begin(), residual_.end(), saved_residual_.begin());
  saved_q_ = q_;
  const MarkerIkStatus saved_status = ik_summary_.status;

  // Release the region and label it again, ICP-style with shrinking gates.
  AssignmentInput input;
  input.predicted = predicted_.data();
  input.gate_m = gate_.data();
  input.num_markers = M;
  input.points = points;
  input.num_points = num_points;
  input.taken = taken_.data();
  input.fixed = fixed_.data();
  auto relabel_region = [&](const Eigen::VectorXd& prior) {
    std::fill(taken_.begin(), taken_.begin() + num_points, 0);
    for (int m = 0; m < M; ++m) {
      fixed_[m] = region_[m] ? 0 : 1;
      if (region_[m]) labels_[m] = -1;
      if (labels_[m] >= 0) taken_[labels_[m]] = 1;
    }
    const double schedule[] = {1.0, 0.75, 0.55, 0.4, 0.28, 0.18, 0.0};
    for (double fraction : schedule) {
      const double gate = std::max(options_.gate_m, fraction * start_gate);
      const KinematicsData& fk = SolvedKinematics();
      for (int m = 0; m < M; ++m) {
        predicted_[m] = fk.marker_in_world[m];
        gate_[m] = region_[m] ? gate : 0.0;
      }
      assigner_.Assign(AssignmentMethod::kExact, input, labels_.data());
      SetTargets(points);
      Solve(prior, step);
      if (!ik_summary_.IsSolutionUsable()) break;
    }
  };
  // Reach seeds alone get the reach tries alone: the ICP from a pose that
  // far off finds nothing.
  const bool reach_only = kind == kReachSeed;
  if (!reach_only) {
    relabel_region(prior_);
    // Before the outlier test: the points the ICP gave may belong to other
    // markers of the region (hand-overs below).
    std::copy(labels_.begin(), labels_.end(), icp_labels_.begin());
    DropOutliers(limit, step);
  }

  // The best relabeling so far: more markers labeled than old_labeled, all
  // within the limit.
  int best_labeled = old_labeled;
  // Among tries that label as many markers, the reach tries below keep the
  // one that turns the region's joints least from the pose before (a
  // chain's two markers exchanged fit it as well, with a joint folded back).
  bool ties_by_motion = false;
  double best_motion = std::numeric_limits<double>::infinity();
  auto region_motion = [&]() {
    Difference(model_, saved_q_, q_, region_motion_);
    double sum = 0;
    for (int l = 0; l < model_.num_links(); ++l) {
      const Link& link = model_.link(l);
      if (link_in_region_[l])
        sum += region_motion_.segment(link.first_dof, link.num_dof).squaredNorm();
    }
    return sum;
  };
  auto keep_if_better = [&]() {
    const int labeled = LabeledWithinLimit(limit);
    if (labeled < best_labeled || labeled < 0) return false;
    const double motion = ties_by_motion ? region_motion() : 0.0;
    if (labeled == best_labeled && !(ties_by_motion && motion < best_motion)) return false;
    best_labeled = labeled;
    best_motion = motion;
    std::copy(labels_.begin(), labels_.end(), best_labels_.begin());
    std::copy(residual_.begin(), residual_.end(), best_residual_.begin());
    best_q_ = q_;
    best_status_ = ik_summary_.status;
    return true;
  };
  // Solves the labels set in labels_ from the pose before, labels the
  // region's unlabeled markers around the pose solved on them, and keeps the
  // result when it is the best so far.
  auto solve_and_complete_region = [&](double completion_gate) {
    SetTargets(points);
    q_ = saved_q_;
    Solve(prior_, step);
    if (!ik_summary_.IsSolutionUsable()) return false;
    std::fill(taken_.begin(), taken_.begin() + num_points, 0);
    for (int m = 0; m < M; ++m) {
      fixed_[m] = region_[m] && labels_[m] < 0 ? 0 : 1;
      if (labels_[m] >= 0) taken_[labels_[m]] = 1;
    }
    const KinematicsData& fk = SolvedKinematics();
    for (int m = 0; m < M; ++m) {
      predicted_[m] = fk.marker_in_world[m];
      gate_[m] = region_[m] ? completion_gate : 0.0;
    }
    assigner_.Assign(AssignmentMethod::kExact, input, labels_.data());
    SetTargets(points);
    Solve(prior_, step);
    DropOutliers(limit, step);
    return keep_if_better();
  };
  const bool icp_kept = !reach_only && keep_if_better();

  // A labeled pair on a seed's link may hold a swap that keeps the seed out
  // (two markers of a foot exchanged turn it, and its third marker's point
  // is then off its prediction): exchange each such pair, label the region's
  // unlabeled markers around the pose solved on that, and keep the first
  // that labels more markers within the limit.
  auto try_link_pair_exchanges = [&]() {
    for (int a = 0; a < M; ++a) {
      if (saved_labels_[a] < 0 || !link_seed_[model_.marker(a).link]) continue;
      for (int b = a + 1; b < M; ++b) {
        if (saved_labels_[b] < 0 || model_.marker(b).link != model_.marker(a).link) continue;
        std::copy(saved_labels_.begin(), saved_labels_.end(), labels_.begin());
        std::swap(labels_[a], labels_[b]);
        if (solve_and_complete_region(options_.gate_m)) return true;
      }
    }
    return false;
  };
  bool found = icp_kept || (!reach_only && try_link_pair_exchanges());

  // The ICP can settle with one marker of a hidden chain on another's point
  // (a shank's ankle marker on the toe's point of a foot kicked far from its
  // held pose), leaving that marker out: hand each point the ICP gave a
  // hidden marker to the markers it left unlabeled on the same chain (where
  // that point is near them), solve on it and label the rest around that;
  // the labeling with the most markers within the limit wins, the ICP's
  // included. Only where the chain's markers over-determine its joints: with
  // one marker per ball joint a wrong point fits as well as the right one.
  if (!reach_only && (!found || icp_kept)) {
    int tries = 0;
    for (int a = 0; a < M && tries < kMaxHandOvers; ++a) {
      const int link_a = model_.marker(a).link;
      if (!region_[a] || icp_labels_[a] < 0 || saved_labels_[a] >= 0) continue;
      const Eigen::Vector3d& point = points[icp_labels_[a]];
      for (int u = 0; u < M && tries < kMaxHandOvers; ++u) {
        const int link_u = model_.marker(u).link;
        if (u == a || !region_[u] || icp_labels_[u] >= 0 || link_labeled_[link_u] ||
            (point - saved_markers_[u]).squaredNorm() >= seed_radius_[u] * seed_radius_[u] ||
            !OnOneChain(link_a, link_u) || !HiddenChainOverdetermined(link_u)) {
          continue;
        }
        ++tries;
        std::copy(icp_labels_.begin(), icp_labels_.end(), labels_.begin());
        labels_[u] = labels_[a];
        labels_[a] = -1;
        found = solve_and_complete_region(options_.gate_m) || found;
      }
    }
  }

  // Within reach: a fast limb (a kick, a punch at 30 Hz: 10-15 cm per frame)
  // whose markers all fell out of their gates is held at its last pose while
  // it moves on, and the ICP from there finds nothing within its gates. Each
  // free point the chain could reach from its labeled parent is given to
  // one of its unlabeled markers; the chain is solved on it and its other
  // markers labeled around that. A lone marker on ball joints fits any point
  // (a ghost as well), so such a try must label two more markers.
  if (!found) {
    const int min_labeled = best_labeled;
    best_labeled = old_labeled + 2;
    ties_by_motion = true;
    int tries = 0;
    for (int u = 0; u < M && tries < kMaxReachTries; ++u) {
      if (!region_[u] || saved_labels_[u] >= 0) continue;
      for (int p = 0; p < num_points && tries < kMaxReachTries; ++p) {
        if (std::find(saved_labels_.begin(), saved_labels_.end(), p) != saved_labels_.end() ||
            !WithinReach(u, points[p], limit)) {
          continue;
        }
        ++tries;
        std::copy(saved_labels_.begin(), saved_labels_.end(), labels_.begin());
        labels_[u] = p;
        // The chain's other joints are still at their held values: its
        // other markers get the widest tracking gate.
        found = solve_and_complete_region(options_.max_gate_m) || found;
      }
    }
    if (!found) best_labeled = min_labeled;
    ties_by_motion = false;
  }

  // From rest: a limb hidden for long is far from the pose it was held in,
  // and the ICP from there can settle on the wrong points. Every link of the
  // region starts again from the model's rest pose, its labeled links too:
  // joints that their markers leave free (an upper arm's twist with the
  // elbow marker alone, a start search's guess for a forearm hidden at the
  // start) can hold a limb where no local step fits its markers again.
  if (!found && !reach_only) {
    rest_prior_ = prior_;
    q_ = saved_q_;
    bool moved = false;
    for (int l = 0; l < model_.num_links(); ++l) {
      const Link& link = model_.link(l);
      if (link.num_dof == 0 || link.parent < 0 || !link_in_region_[l]) continue;
      q_.segment(link.first_dof, link.num_dof) = rest_pose_.segment(link.first_dof, link.num_dof);
      rest_prior_.segment(link.first_dof, link.num_dof) =
          rest_pose_.segment(link.first_dof, link.num_dof);
      moved = true;
    }
    if (moved) {
      std::copy(saved_labels_.begin(), saved_labels_.end(), labels_.begin());
      relabel_region(rest_prior_);
      DropOutliers(limit, step);
      found = keep_if_better();
    }
  }

  if (found) {
    std::copy(best_labels_.begin(), best_labels_.end(), labels_.begin());
    std::copy(best_residual_.begin(), best_residual_.end(), residual_.begin());
    q_ = best_q_;
    ik_summary_.status = best_status_;
    SetTargets(points);
    ++step->num_relabeled;
    for (int m = 0; m < M; ++m) {
      if (labels_[m] >= 0 && labels_[m] != saved_labels_[m]) {
        if (saved_labels_[m] >= 0) {
          exchanged_[m] = 1;
          new_label_[m] = 0;
        } else {
          new_label_[m] = 1;
        }
      }
    }
    return;
  }
  // Not better: the labels and pose before.
  std::copy(saved_labels_.begin(), saved_labels_.end(), labels_.begin());
  std::copy(saved_residual_.begin(), saved_residual_.end(), residual_.begin());
  q_ = saved_q_;
  ik_summary_.status = saved_status;
  SetTargets(points);
}

bool Tracker::OnOneChain(int link_a, int link_b) const {
  auto below = [&](int top, int l) {
    for (; l >= 0; l = model_.link(l).parent) {
      if (l == top) return true;
    }
    return false;
  };
  return below(link_a, link_b) || below(link_b, link_a);
}

bool Tracker::WithinReach(int m, const Eigen::Vector3d& point, double limit) const {
  // The hidden chain's first link below the nearest labeled one; its joint
  // sits where the labeled parent puts it.
  // Only markers the last frame lost too: a limb that was labeled there is
  // near its held pose, and the other relabelings handle it.
  const int link = model_.marker(m).link;
  if (link_labeled_[link] || !(model_.marker(m).weight > 0) || frames_unseen_[m] < 1) {
    return false;
  }
  int first = link;
  double reach = model_.marker(m).marker_in_link.norm();
  for (;;) {
    const Link& l = model_.link(first);
    if (l.parent < 0) return false;  // no labeled ancestor
    for (int d = l.first_dof; d < l.first_dof + l.num_dof; ++d) {
      if (!model_.dof(d).rotational) return false;  // reach unbounded
    }
    if (link_labeled_[l.parent]) break;
    reach += l.parent_from_joint.translation.norm();
    first = l.parent;
  }
  const double distance = (point - saved_origins_[first]).norm();
  // A marker on the first link itself lies on a sphere about its joint.
  const double tolerance = std::max(limit, kReachToleranceM);
  const double nearest = link == first ? reach - tolerance : 0.0;
  return distance <= reach + tolerance && distance >= nearest;
}

bool Tracker::HiddenChainOverdetermined(int link) const {
  int dof = 0, markers = 0;
  for (int l = link; l >= 0 && !link_labeled_[l]; l = model_.link(l).parent) {
    dof += model_.link(l).num_dof;
    markers += link_weighted_markers_[l];
  }
  return 3 * markers > dof;
}

void Tracker::HoldThinlySeenBallJoints() {
  // Labeled markers per subtree; parents come before children.
  std::fill(subtree_labeled_.begin(), subtree_labeled_.end(), 0);
  std::fill(subtree_hidden_long_.begin(), subtree_hidden_long_.end(), 0);
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels_[m] >= 0) {
      ++subtree_labeled_[model_.marker(m).link];
    } else if (model_.marker(m).weight > 0 && frames_unseen_[m] >= kLongHiddenFrames) {
      ++subtree_hidden_long_[model_.marker(m).link];
    }
  }
  for (int l = model_.num_links() - 1; l > 0; --l) {
    const int parent = model_.link(l).parent;
    if (parent < 0) continue;
    subtree_labeled_[parent] += subtree_labeled_[l];
    subtree_hidden_long_[parent] += subtree_hidden_long_[l];
  }
  const Eigen::VectorXd& last = history_.Get(0);
  for (int l = 0; l < model_.num_links(); ++l) {
    const Link& link = model_.link(l);
    if (link.parent < 0 || link.num_dof < 3 || subtree_labeled_[l] != 1 ||
        subtree_markers_[l] < 2 || subtree_hidden_long_[l] != subtree_markers_[l] - 1) {
      continue;
    }
    prior_.segment(link.first_dof, link.num_dof) = last.segment(link.first_dof, link.num_dof);
  }
}

double Tracker::LabeledRmsResidual() const {
  double sum_r2 = 0;
  int labeled = 0;
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels_[m] < 0) continue;
    sum_r2 += residual_[m] * residual_[m];
    ++labeled;
  }
  return labeled > 0 ? std::sqrt(sum_r2 / labeled) : 0.0;
}

int Tracker::LabeledWithinLimit(double limit) const {
  if (!ik_summary_.IsSolutionUsable()) return -1;
  int labeled = 0;
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels_[m] < 0) continue;
    if (residual_[m] > limit) return -1;
    ++labeled;
  }
  return labeled;
}

TrackStep Tracker::Step(const Eigen::Vector3d* points, int num_points, const FrameLabelsView& out) {
  MC_CHECK(tracking_) << "Tracker::Step before Start";
  MC_CHECK(num_points <= static_cast<int>(taken_.size()))
      << num_points << " points, sized for " << taken_.size();
  points_ = points;
  const int M = model_.num_markers();
  TrackStep step;

  // Gates: the base gate, wider after a gap and for fast markers; markers
  // without weight never label.
  auto set_gates = [&]() {
    for (int m = 0; m < M; ++m) gate_[m] = PredictionGate(m, predicted_[m]);
  };

  // Predict and label with every predictor; keep the cheapest labeling.
  AssignmentInput input;
  input.predicted = predicted_.data();
  input.gate_m = gate_.data();
  input.num_markers = M;
  input.points = points;
  input.num_points = num_points;
  double best_cost = std::numeric_limits<double>::infinity();
  int best = -1;
  for (size_t p = 0; p < options_.predictors.size(); ++p) {
    if (options_.predictors[p].history > history_.size()) continue;
    history_.Predict(weights_[p], &predicted_pose_[p]);
    ForwardKinematics(model_, predicted_pose_[p], &fk_);
    for (int m = 0; m < M; ++m) predicted_[m] = fk_.marker_in_world[m];
    set_gates();
    const AssignmentResult r = assigner_.Assign(
        options_.assignment, input, candidate_labels_[p].data(), candidate_exchanged_[p].data());
    if (r.cost < best_cost) {
      best_cost = r.cost;
      best = static_cast<int>(p);
    }
  }
  if (best < 0) {
    // History shorter than every predictor: hold the last pose.
    best = 0;
    predicted_pose_[0] = history_.Get(0);
    ForwardKinematics(model_, predicted_pose_[0], &fk_);
    for (int m = 0; m < M; ++m) predicted_[m] = fk_.marker_in_world[m];
    set_gates();
    const AssignmentResult r = assigner_.Assign(
        options_.assignment, input, candidate_labels_[0].data(), candidate_exchanged_[0].data());
    best_cost = r.cost;
  }
  step.predictor = best;
  step.cost = best_cost;
  const Eigen::VectorXd& predicted_pose = predicted_pose_[best];
  std::copy(candidate_labels_[best].begin(), candidate_labels_[best].end(), labels_.begin());
  std::copy(candidate_exchanged_[best].begin(), candidate_exchanged_[best].end(),
            exchanged_.begin());
  for (int m = 0; m < M; ++m) step.num_exchanged += exchanged_[m];
  std::fill(new_label_.begin(), new_label_.end(), 0);

  // Solve on the labeled markers, warm-started and pulled towards the prediction.
  SetTargets(points);
  q_ = predicted_pose;
  prior_ = predicted_pose;
  HoldThinlySeenBallJoints();
  Solve(prior_, &step);

  // Refine: label again around the solved pose (it is this frame's, so the
  // gates lose their speed term); solve again when labels changed. A fast
  // limb's prediction can be off by its markers' spacing; its solved pose,
  // held by the markers that did label right, is much closer.
  const double limit = OutlierLimit();
  input.gate_m = gate_.data();
  for (int round = 0; round < options_.refine_rounds && ik_summary_.IsSolutionUsable(); ++round) {
    const KinematicsData& fk = SolvedKinematics();
    for (int m = 0; m < M; ++m) {
      predicted_[m] = fk.marker_in_world[m];
      gate_[m] = model_.marker(m).weight > 0
                     ? std::min(options_.max_gate_m,
                                options_.gate_m + options_.gap_gate_growth_m * frames_unseen_[m])
                     : 0.0;
    }
    std::copy(labels_.begin(), labels_.end(), refined_.begin());
    assigner_.Assign(options_.assignment, input, refined_.data());
    if (std::equal(refined_.begin(), refined_.end(), labels_.begin())) break;
    std::copy(refined_.begin(), refined_.end(), labels_.begin());
    SetTargets(points);
    Solve(prior_, &step);
  }

  // Swaps: an ambiguous pair whose exchange the joint space prefers.
  if (options_.swap_extra_cost > 0 && ik_summary_.IsSolutionUsable()) {
    CheckSwaps(points, predicted_pose, &step);
  }

  // Verify: unlabel the worst marker while its residual is over the limit.
  step.num_dropped += DropOutliers(limit, &step);

  // Extend: unlabeled markers against the points left, around the solved
  // pose; then, where an unlabeled marker still has a point left near it, a
  // local relabeling of its neighbourhood (relabel_neighbourhood).
  auto mark_taken = [&]() {
    std::fill(taken_.begin(), taken_.begin() + num_points, 0);
    int unlabeled = 0;
    for (int m = 0; m < M; ++m) {
      if (labels_[m] >= 0) {
        taken_[labels_[m]] = 1;
        fixed_[m] = 1;
      } else {
        fixed_[m] = model_.marker(m).weight > 0 ? 0 : 1;
        unlabeled += fixed_[m] ? 0 : 1;
      }
    }
    return unlabeled;
  };
  if (mark_taken() > 0 && ik_summary_.IsSolutionUsable()) {
    const KinematicsData& fk = SolvedKinematics();
    for (int m = 0; m < M; ++m) predicted_[m] = fk.marker_in_world[m];
    input.taken = taken_.data();
    input.fixed = fixed_.data();
    const AssignmentResult r = assigner_.Assign(options_.assignment, input, labels_.data());
    if (r.num_labeled > 0) {
      for (int m = 0; m < M; ++m) new_label_[m] = !fixed_[m] && labels_[m] >= 0;
      SetTargets(points);
      Solve(prior_, &step);
      step.num_dropped += DropOutliers(limit, &step);
    }
    if (options_.relabel_gate_m > 0 && mark_taken() > 0 && ik_summary_.IsSolutionUsable()) {
      RelabelNeighbourhoods(points, num_points, limit, &step);
    }
  }
  // Hold the DOF no labeled marker sees at their last value.
  std::fill(dof_observed_.begin(), dof_observed_.end(), 0);
  int labeled = 0;
  double sum_r2 = 0;
  for (int m = 0; m < M; ++m) {
    if (labels_[m] < 0) continue;
    ++labeled;
    sum_r2 += residual_[m] * residual_[m];
    for (int d : model_.LinkSupport(model_.marker(m).link)) dof_observed_[d] = 1;
  }
  const bool solved = ik_summary_.IsSolutionUsable();
  const Eigen::VectorXd& last = history_.Get(0);
  for (int d = 0; d < model_.num_dof(); ++d) {
    if (!solved || !dof_observed_[d]) q_[d] = last[d];
  }
  step.num_labeled = labeled;
  step.rms_residual_m = labeled > 0 ? std::sqrt(sum_r2 / labeled) : kNaN;
  if (solved && labeled > 0) {
    recent_rms_[next_recent_] = step.rms_residual_m;
    next_recent_ = (next_recent_ + 1) % kMedianWindow;
    num_recent_ = std::min(num_recent_ + 1, kMedianWindow);
    std::copy(recent_rms_.begin(), recent_rms_.begin() + num_recent_, sorted_rms_.begin());
    std::nth_element(sorted_rms_.begin(), sorted_rms_.begin() + num_recent_ / 2,
                     sorted_rms_.begin() + num_recent_);
    median_rms_ = sorted_rms_[num_recent_ / 2];
  }

  // Outputs and per-marker state.
  const double sigma = limit / 3;
  for (int m = 0; m < M; ++m) {
    const int p = labels_[m];
    out.point_of_marker[m] = p;
    if (p < 0) {
      out.flags[m] = 0;
      out.confidence[m] = NAN;
      ++frames_unseen_[m];
      continue;
    }
    uint8_t flags = kLabelMeasured;
    if (frames_unseen_[m] > 0 && seen_ever_[m]) {
      flags |= kLabelReacquired;
      ++step.num_reacquired;
    }
    if (exchanged_[m] && !new_label_[m]) flags |= kLabelRelabeled;
    out.flags[m] = flags;
    const double z = residual_[m] / sigma;
    out.confidence[m] = static_cast<float>(std::exp(-0.5 * z * z));
    frames_unseen_[m] = 0;
    seen_ever_[m] = 1;
  }
  for (int d = 0; d < model_.num_dof(); ++d) out.q[d] = q_[d];
  history_.Push(q_);
  ForwardKinematics(model_, q_, &fk_);
  last_markers_ = fk_.marker_in_world;

  const int active =
      std::max(options_.ik.min_markers, static_cast<int>(std::ceil(options_.lost_fraction * M)));
  lost_count_ = labeled < active ? lost_count_ + 1 : 0;
  if (lost_count_ >= options_.lost_frames) {
    tracking_ = false;
    step.lost = true;
  }
  return step;
}

}  // namespace mc
