#include "pipeline/labeling/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/util/error.h"
#include "core/util/options_check.h"
#include "formats/stage/labels_file.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

RelabelOptions RelabelSettings(const TrackerOptions& options) {
  RelabelOptions relabel;
  relabel.relabel_gate_m = options.relabel_gate_m;
  relabel.gate_m = options.gate_m;
  relabel.max_gate_m = options.max_gate_m;
  relabel.gap_gate_growth_m = options.gap_gate_growth_m;
  relabel.max_outlier_drops = options.max_outlier_drops;
  return relabel;
}

int MaxHistory(const std::vector<PredictorSpec>& specs) {
  int history = 1;
  for (const PredictorSpec& s : specs) history = std::max(history, s.history);
  return history;
}

}  // namespace

void TrackerOptions::Validate() const {
  Require(!predictors.empty(), "TrackerOptions", "predictors", "must name at least one predictor");
  for (const PredictorSpec& s : predictors) {
    Require(s.order >= 0 && s.order <= 4, "TrackerOptions", "predictors",
            "orders must be 0..4 (" + s.Name() + ")");
    Require(s.history >= s.order + 1 && s.history <= 32, "TrackerOptions", "predictors",
            "need K + 1 <= F <= 32 (" + s.Name() + ")");
  }
  Require(gate_m > 0 && std::isfinite(gate_m), "TrackerOptions", "gate_m", "must be > 0");
  Require(gap_gate_growth_m >= 0 && std::isfinite(gap_gate_growth_m), "TrackerOptions",
          "gap_gate_growth_m", "must be >= 0");
  Require(speed_gate_fraction >= 0 && std::isfinite(speed_gate_fraction), "TrackerOptions",
          "speed_gate_fraction", "must be >= 0");
  Require(max_gate_m >= gate_m && std::isfinite(max_gate_m), "TrackerOptions", "max_gate_m",
          "must be >= gate_m");
  Require(outlier_min_m > 0 && std::isfinite(outlier_min_m), "TrackerOptions", "outlier_min_m",
          "must be > 0");
  Require(outlier_ratio >= 1 && std::isfinite(outlier_ratio), "TrackerOptions", "outlier_ratio",
          "must be >= 1");
  Require(max_outlier_drops >= 0, "TrackerOptions", "max_outlier_drops", "must be >= 0");
  Require(refine_rounds >= 0, "TrackerOptions", "refine_rounds", "must be >= 0");
  Require(relabel_gate_m >= 0 && std::isfinite(relabel_gate_m), "TrackerOptions", "relabel_gate_m",
          "must be >= 0");
  Require(lost_fraction >= 0 && lost_fraction <= 1, "TrackerOptions", "lost_fraction",
          "must be in [0, 1]");
  Require(lost_frames >= 1, "TrackerOptions", "lost_frames", "must be >= 1");
  Require(swap.max_extra_cost >= 0 && std::isfinite(swap.max_extra_cost), "TrackerOptions",
          "swap.max_extra_cost", "must be >= 0");
  Require(swap.keep_below_fraction > 0 && swap.keep_below_fraction <= 1, "TrackerOptions",
          "swap.keep_below_fraction", "must be in (0, 1]");
  Require(swap.link_residual_fraction > 0, "TrackerOptions", "swap.link_residual_fraction",
          "must be > 0");
  Require(swap.max_residual_pairs >= 0 && swap.max_residual_pairs <= SwapChecker::kMaxPairs,
          "TrackerOptions", "swap.max_residual_pairs",
          "must be in [0, " + std::to_string(SwapChecker::kMaxPairs) + "]");
  Require(swap.max_pairs >= 0 && swap.max_pairs <= SwapChecker::kMaxPairs, "TrackerOptions",
          "swap.max_pairs", "must be in [0, " + std::to_string(SwapChecker::kMaxPairs) + "]");
  Require(swap.undo_rms_rise >= 1 && std::isfinite(swap.undo_rms_rise), "TrackerOptions",
          "swap.undo_rms_rise", "must be >= 1");
  Require(cluster.max_turn_rad >= 0 && cluster.max_turn_rad <= 3.2, "TrackerOptions",
          "cluster.max_turn_rad", "must be in [0, 3.2] (0: no cluster check)");
  Require(cluster.parent_reach_m >= 0 && std::isfinite(cluster.parent_reach_m), "TrackerOptions",
          "cluster.parent_reach_m", "must be >= 0");
  Require(cluster.fit_rise >= 1 && std::isfinite(cluster.fit_rise), "TrackerOptions",
          "cluster.fit_rise", "must be >= 1");
  Require(cluster.limit_fit_fraction > 0 && cluster.limit_fit_fraction <= 1, "TrackerOptions",
          "cluster.limit_fit_fraction", "must be in (0, 1]");
  Require(cluster.fit_slack_m >= 0 && std::isfinite(cluster.fit_slack_m), "TrackerOptions",
          "cluster.fit_slack_m", "must be >= 0");
  ik.Validate();
}

Tracker::Tracker(const Model& model, const TrackerOptions& options, int max_points)
    : model_(model),
      options_(options),
      history_(model, MaxHistory(options.predictors)),
      fk_(model),
      fit_(model, options.ik),
      swap_checker_(model),
      cluster_checker_(model, options.cluster),
      rest_(model.DefaultPose()),
      cluster_prior_(model.num_dof()),
      relabeler_(model, RelabelSettings(options), max_points),
      swap_workspace_(model),
      swap_predicted_(model.num_markers()),
      swap_gate_(model.num_markers(), 0),
      labels_before_swap_(model.num_markers(), -1),
      exchanged_before_swap_(model.num_markers(), 0),
      q_before_swap_(model.num_dof()),
      frames_unseen_(model.num_markers(), 0),
      frames_unplaced_(model.num_markers(), 0),
      seen_ever_(model.num_markers(), 0),
      gate_(model.num_markers(), 0),
      predicted_(model.num_markers()),
      last_markers_(model.num_markers(), Eigen::Vector3d::Zero()),
      candidate_labels_(options.predictors.size(), std::vector<int>(model.num_markers(), -1)),
      candidate_exchanged_(options.predictors.size(), std::vector<uint8_t>(model.num_markers(), 0)),
      refined_(model.num_markers(), -1),
      exchanged_(model.num_markers(), 0),
      fixed_(model.num_markers(), 0),
      new_label_(model.num_markers(), 0),
      subtree_labeled_(model.num_links(), 0),
      subtree_hidden_long_(model.num_links(), 0),
      subtree_markers_(model.num_links(), 0),
      link_labeled_(model.num_links(), 0),
      taken_(std::max(1, max_points), 0),
      predicted_pose_(options.predictors.size(), Eigen::VectorXd::Zero(model.num_dof())),
      prior_(model.num_dof()),
      dof_observed_(model.num_dof(), 0) {
  options_.Validate();
  for (const PredictorSpec& s : options_.predictors) {
    weights_.push_back(PolynomialExtrapolationWeights(s.order, s.history));
  }
  const int slots = model.num_markers() + static_cast<int>(options_.decoys.size());
  assigner_.Reserve(slots, max_points);
  if (!options_.decoys.empty()) {
    for (const Marker& decoy : options_.decoys) {
      MC_CHECK(decoy.link >= 0 && decoy.link < model.num_links()) << "decoy on link " << decoy.link;
    }
    slot_predicted_.resize(slots);
    slot_gate_.resize(slots);
    slot_labels_.resize(slots);
    slot_exchanged_.resize(slots);
    slot_fixed_.resize(slots);
    link_gate_.resize(model.num_links());
    decoy_points_.assign(options_.decoys.size(), -1);
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    if (!(model.marker(m).weight > 0)) continue;
    for (int l = model.marker(m).link; l >= 0; l = model.link(l).parent) ++subtree_markers_[l];
  }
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
  std::fill(frames_unplaced_.begin(), frames_unplaced_.end(), 0);
  recent_rms_.Clear();
  median_rms_ = 0;
}

double Tracker::OutlierLimit() const {
  return std::max(options_.outlier_min_m, options_.outlier_ratio * median_rms_);
}

double Tracker::Gate(int m, double speed_m) const {
  if (!(model_.marker(m).weight > 0)) return 0.0;
  return std::min(options_.max_gate_m, options_.gate_m +
                                           options_.gap_gate_growth_m * frames_unplaced_[m] +
                                           options_.speed_gate_fraction * speed_m);
}

AssignmentResult Tracker::Assign(const KinematicsData& pose, const Eigen::Vector3d* points,
                                 int num_points, bool use_taken, int* labels, uint8_t* exchanged) {
  const int M = model_.num_markers();
  AssignmentInput input;
  input.predicted = predicted_.data();
  input.gate_m = gate_.data();
  input.num_markers = M;
  input.points = points;
  input.num_points = num_points;
  if (use_taken) {
    input.taken = taken_.data();
    input.fixed = fixed_.data();
  }
  if (options_.decoys.empty())
    return assigner_.Assign(options_.assignment, input, labels, exchanged);
  // The decoys' slots after the markers': a decoy is predicted as well as
  // its link's markers, so it gets their widest gate (the base gate on a
  // link without markers).
  std::fill(link_gate_.begin(), link_gate_.end(), options_.gate_m);
  for (int m = 0; m < M; ++m) {
    double& g = link_gate_[model_.marker(m).link];
    g = std::max(g, gate_[m]);
  }
  std::copy(predicted_.begin(), predicted_.end(), slot_predicted_.begin());
  std::copy(gate_.begin(), gate_.end(), slot_gate_.begin());
  std::copy(labels, labels + M, slot_labels_.begin());
  if (use_taken) std::copy(fixed_.begin(), fixed_.end(), slot_fixed_.begin());
  for (size_t d = 0; d < options_.decoys.size(); ++d) {
    const Marker& decoy = options_.decoys[d];
    slot_predicted_[M + d] = pose.world_from_link_rotation[decoy.link] * decoy.marker_in_link +
                             pose.link_origin_in_world[decoy.link];
    slot_gate_[M + d] = link_gate_[decoy.link];
    // Around a solved pose (use_taken) a decoy keeps the point it took
    // there, as the labeled markers keep theirs.
    slot_labels_[M + d] = use_taken ? decoy_points_[d] : -1;
    slot_fixed_[M + d] = slot_labels_[M + d] >= 0 ? 1 : 0;
  }
  input.predicted = slot_predicted_.data();
  input.gate_m = slot_gate_.data();
  input.num_markers = static_cast<int>(slot_predicted_.size());
  if (use_taken) input.fixed = slot_fixed_.data();
  AssignmentResult result = assigner_.Assign(options_.assignment, input, slot_labels_.data(),
                                             exchanged ? slot_exchanged_.data() : nullptr);
  std::copy(slot_labels_.begin(), slot_labels_.begin() + M, labels);
  if (exchanged) std::copy(slot_exchanged_.begin(), slot_exchanged_.begin() + M, exchanged);
  for (size_t d = 0; d < decoy_points_.size(); ++d) {
    const int p = slot_labels_[M + d];
    if (!use_taken || decoy_points_[d] < 0) result.num_labeled -= p >= 0 ? 1 : 0;
    decoy_points_[d] = p;
  }
  return result;
}

int Tracker::MarkTaken(int num_points) {
  const std::vector<int>& labels = fit_.labels();
  std::fill(taken_.begin(), taken_.begin() + num_points, 0);
  int unlabeled = 0;
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels[m] >= 0) {
      taken_[labels[m]] = 1;
      fixed_[m] = 1;
    } else {
      fixed_[m] = model_.marker(m).weight > 0 ? 0 : 1;
      unlabeled += fixed_[m] ? 0 : 1;
    }
  }
  // The decoys' points are no marker's either (the relabeling's too).
  for (const int p : decoy_points_) {
    if (p >= 0 && p < num_points) taken_[p] = 1;
  }
  return unlabeled;
}

TrackStep Tracker::Step(const Eigen::Vector3d* points, int num_points, const FrameLabelsView& out) {
  MC_CHECK(tracking_) << "Tracker::Step before Start";
  MC_CHECK(num_points <= static_cast<int>(taken_.size()))
      << num_points << " points, sized for " << taken_.size();
  TrackStep step;
  fit_.ResetIterations();
  std::fill(decoy_points_.begin(), decoy_points_.end(), -1);  // last frame's indices
  using Clock = std::chrono::steady_clock;
  Clock::time_point last = Clock::now();
  auto lap = [&](double* seconds) {
    const Clock::time_point now = Clock::now();
    *seconds += std::chrono::duration<double>(now - last).count();
    last = now;
  };
  const int best = PredictAndLabel(points, num_points, &step);
  lap(&timings_.predict_label);
  const Eigen::VectorXd& predicted_pose = predicted_pose_[best];
  const double limit = OutlierLimit();
  SolveAndRefine(points, num_points, predicted_pose);
  lap(&timings_.solve_refine);
  // Swaps: an ambiguous pair whose exchange the joint space prefers.
  if (options_.swap.max_extra_cost > 0 && fit_.usable()) {
    CheckSwaps(points, predicted_pose, &step);
  }
  CheckTurnedClusters(points, &step);
  lap(&timings_.swaps);
  // Verify: unlabel the worst marker while its residual is over the limit.
  step.num_dropped += DropOutliers(limit);
  lap(&timings_.verify);
  Extend(points, num_points, limit, &step);
  lap(&timings_.extend);
  HoldUnseenDofAndUpdateMedian(&step);
  Output(limit, out, &step);
  lap(&timings_.output);
  ++timings_.frames;
  step.ik_iterations = fit_.iterations();
  return step;
}

int Tracker::PredictAndLabel(const Eigen::Vector3d* points, int num_points, TrackStep* step) {
  const int M = model_.num_markers();
  // Predictor p's pose (set in predicted_pose_[p]) labeled into its candidates.
  auto label_prediction = [&](int p) {
    ForwardKinematics(model_, predicted_pose_[p], &fk_);
    for (int m = 0; m < M; ++m) {
      predicted_[m] = fk_.marker_in_world[m];
      gate_[m] = PredictionGate(m, predicted_[m]);
    }
    return Assign(fk_, points, num_points, /*use_taken=*/false, candidate_labels_[p].data(),
                  candidate_exchanged_[p].data())
        .cost;
  };
  double best_cost = std::numeric_limits<double>::infinity();
  int best = -1;
  for (size_t p = 0; p < options_.predictors.size(); ++p) {
    if (options_.predictors[p].history > history_.size()) continue;
    history_.Predict(weights_[p], &predicted_pose_[p]);
    const double cost = label_prediction(static_cast<int>(p));
    if (cost < best_cost) {
      best_cost = cost;
      best = static_cast<int>(p);
    }
  }
  if (best < 0) {
    // History shorter than every predictor: hold the last pose.
    best = 0;
    predicted_pose_[0] = history_.Get(0);
    best_cost = label_prediction(0);
  }
  step->predictor = best;
  step->cost = best_cost;
  std::copy(candidate_labels_[best].begin(), candidate_labels_[best].end(), fit_.labels().begin());
  std::copy(candidate_exchanged_[best].begin(), candidate_exchanged_[best].end(),
            exchanged_.begin());
  for (int m = 0; m < M; ++m) step->num_exchanged += exchanged_[m];
  std::fill(new_label_.begin(), new_label_.end(), 0);
  return best;
}

void Tracker::SolveAndRefine(const Eigen::Vector3d* points, int num_points,
                             const Eigen::VectorXd& predicted_pose) {
  // Solve on the labeled markers, warm-started and pulled towards the
  // prediction.
  fit_.SetTargets(points);
  fit_.q() = predicted_pose;
  prior_ = predicted_pose;
  HoldThinlySeenBallJoints();
  fit_.Solve(prior_);
  // Refine: label again around the solved pose (it is this frame's, so the
  // gates lose their speed term); solve again when labels changed. A fast
  // limb's prediction can be off by its markers' spacing; its solved pose,
  // held by the markers that did label right, is much closer.
  std::vector<int>& labels = fit_.labels();
  for (int round = 0; round < options_.refine_rounds && fit_.usable(); ++round) {
    const KinematicsData& fk = fit_.SolvedKinematics();
    for (int m = 0; m < model_.num_markers(); ++m) {
      predicted_[m] = fk.marker_in_world[m];
      gate_[m] = Gate(m, 0.0);
    }
    std::copy(labels.begin(), labels.end(), refined_.begin());
    Assign(fk, points, num_points, /*use_taken=*/false, refined_.data());
    if (std::equal(refined_.begin(), refined_.end(), labels.begin())) break;
    std::copy(refined_.begin(), refined_.end(), labels.begin());
    fit_.SetTargets(points);
    fit_.Solve(prior_);
  }
}

void Tracker::Extend(const Eigen::Vector3d* points, int num_points, double limit, TrackStep* step) {
  // Unlabeled markers against the points left, around the solved pose;
  // then, where an unlabeled marker still has a point left near it, a
  // local relabeling of its neighbourhood (relabel.h).
  if (MarkTaken(num_points) == 0 || !fit_.usable()) return;
  std::vector<int>& labels = fit_.labels();
  const KinematicsData& fk = fit_.SolvedKinematics();
  // The solved pose's gates (no speed term), as the refine rounds set them:
  // with refine_rounds 0 gate_ would still hold the last prediction's.
  for (int m = 0; m < model_.num_markers(); ++m) {
    predicted_[m] = fk.marker_in_world[m];
    gate_[m] = Gate(m, 0.0);
  }
  const AssignmentResult r = Assign(fk, points, num_points, /*use_taken=*/true, labels.data());
  if (r.num_labeled > 0) {
    for (int m = 0; m < model_.num_markers(); ++m) new_label_[m] = !fixed_[m] && labels[m] >= 0;
    fit_.SetTargets(points);
    fit_.Solve(prior_);
    step->num_dropped += DropOutliers(limit);
  }
  if (options_.relabel_gate_m > 0 && MarkTaken(num_points) > 0 && fit_.usable()) {
    RelabelFrame frame;
    frame.points = points;
    frame.num_points = num_points;
    frame.limit_m = limit;
    frame.frames_unseen = frames_unseen_.data();
    frame.taken = taken_.data();
    frame.fixed = fixed_.data();
    frame.prior = &prior_;
    if (relabeler_.Run(frame, &fit_, exchanged_.data(), new_label_.data())) {
      ++step->num_relabeled;
    }
  }
}

void Tracker::HoldUnseenDofAndUpdateMedian(TrackStep* step) {
  const std::vector<int>& labels = fit_.labels();
  const std::vector<double>& residual = fit_.residual();
  Eigen::VectorXd& q = fit_.q();
  std::fill(dof_observed_.begin(), dof_observed_.end(), 0);
  int labeled = 0;
  double sum_r2 = 0;
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels[m] < 0) continue;
    ++labeled;
    sum_r2 += residual[m] * residual[m];
    for (int d : model_.LinkSupport(model_.marker(m).link)) dof_observed_[d] = 1;
  }
  const bool solved = fit_.usable();
  const Eigen::VectorXd& last = history_.Get(0);
  for (int d = 0; d < model_.num_dof(); ++d) {
    if (!solved || !dof_observed_[d]) q[d] = last[d];
  }
  step->num_labeled = labeled;
  step->rms_residual_m = labeled > 0 ? std::sqrt(sum_r2 / labeled) : kNaN;
  if (solved && labeled > 0) {
    recent_rms_.Add(step->rms_residual_m);
    median_rms_ = recent_rms_.Median();
  }
}

void Tracker::Output(double limit, const FrameLabelsView& out, TrackStep* step) {
  const int M = model_.num_markers();
  const std::vector<int>& labels = fit_.labels();
  const std::vector<double>& residual = fit_.residual();
  const double sigma = limit / 3;
  std::fill(link_labeled_.begin(), link_labeled_.end(), 0);
  for (int m = 0; m < M; ++m) link_labeled_[model_.marker(m).link] += labels[m] >= 0;
  for (int m = 0; m < M; ++m) {
    const int p = labels[m];
    out.point_of_marker[m] = p;
    if (p < 0) {
      out.flags[m] = 0;
      out.confidence[m] = NAN;
      ++frames_unseen_[m];
      const bool placed = link_labeled_[model_.marker(m).link] >= kPlacingMarkers;
      frames_unplaced_[m] = placed ? 0 : frames_unplaced_[m] + 1;
      continue;
    }
    uint8_t flags = kLabelMeasured;
    if (frames_unseen_[m] > 0 && seen_ever_[m]) {
      flags |= kLabelReacquired;
      ++step->num_reacquired;
    }
    if (exchanged_[m] && !new_label_[m]) flags |= kLabelRelabeled;
    out.flags[m] = flags;
    const double z = residual[m] / sigma;
    out.confidence[m] = static_cast<float>(std::exp(-0.5 * z * z));
    frames_unseen_[m] = 0;
    frames_unplaced_[m] = 0;
    seen_ever_[m] = 1;
  }
  const Eigen::VectorXd& q = fit_.q();
  for (int d = 0; d < model_.num_dof(); ++d) out.q[d] = q[d];
  history_.Push(q);
  ForwardKinematics(model_, q, &fk_);
  last_markers_ = fk_.marker_in_world;

  const int active =
      std::max(options_.ik.min_markers, static_cast<int>(std::ceil(options_.lost_fraction * M)));
  lost_count_ = step->num_labeled < active ? lost_count_ + 1 : 0;
  if (lost_count_ >= options_.lost_frames) {
    tracking_ = false;
    step->lost = true;
  }
}

void Tracker::CheckSwaps(const Eigen::Vector3d* points, const Eigen::VectorXd& predicted_pose,
                         TrackStep* step) {
  const int M = model_.num_markers();
  std::vector<int>& labels = fit_.labels();
  Eigen::VectorXd& q = fit_.q();
  ForwardKinematics(model_, predicted_pose, &fk_);
  for (int m = 0; m < M; ++m) {
    swap_predicted_[m] = fk_.marker_in_world[m];
    swap_gate_[m] = PredictionGate(m, swap_predicted_[m]);
  }
  if (swap_checker_.FindPairs(swap_predicted_.data(), swap_gate_.data(), labels.data(), points,
                              options_.swap.max_extra_cost, fit_.residual().data(),
                              options_.swap.link_residual_fraction * OutlierLimit()) == 0) {
    return;
  }
  q_before_swap_ = q;
  std::copy(labels.begin(), labels.end(), labels_before_swap_.begin());
  std::copy(exchanged_.begin(), exchanged_.end(), exchanged_before_swap_.begin());
  const double rms_before = fit_.LabeledRmsResidual();
  const int kept = swap_checker_.Resolve(model_, options_.ik, options_.swap, points, prior_,
                                         fit_.summary().final_cost, labels.data(), &fit_.targets(),
                                         &q, &swap_workspace_, exchanged_.data());
  if (kept == 0) return;
  fit_.Solve(prior_);
  // The check is for pairs the IK fits either way. A marker with two more
  // labeled markers on its link is held by that link's rigid fit: when the
  // exchange moves one and the markers then fit clearly worse, the fit has
  // told the labelings apart (seen: a wrist marker 2-3 cm from a finger
  // marker, exchanged on a 0.8 cost ratio of the near-rest solves while the
  // RMS residual rose from 0.2-0.3 mm to 1.4-2.4 mm), so it is undone.
  if (fit_.LabeledRmsResidual() > options_.swap.undo_rms_rise * rms_before) {
    bool rigid = false;
    for (int m = 0; m < M && !rigid; ++m) {
      if (labels[m] == labels_before_swap_[m]) continue;
      int mates = 0;
      for (int k = 0; k < M; ++k) {
        mates += k != m && labels[k] >= 0 && model_.marker(k).link == model_.marker(m).link;
      }
      rigid = mates >= 2;
    }
    if (rigid) {
      std::copy(labels_before_swap_.begin(), labels_before_swap_.end(), labels.begin());
      std::copy(exchanged_before_swap_.begin(), exchanged_before_swap_.end(), exchanged_.begin());
      fit_.SetTargets(points);
      q = q_before_swap_;
      fit_.Solve(prior_);
      return;
    }
  }
  step->num_swaps_fixed += kept;
  // The joints the exchange turned were wrong in the history too: hold them
  // there, or the predictors would extrapolate the jump.
  for (int l = 0; l < model_.num_links(); ++l) {
    const Link& link = model_.link(l);
    if (link.num_dof == 0) continue;
    const double jump = (q.segment(link.first_dof, link.num_dof) -
                         q_before_swap_.segment(link.first_dof, link.num_dof))
                            .cwiseAbs()
                            .maxCoeff();
    if (jump > options_.swap.jump_rad) history_.Hold(link.first_dof, link.num_dof, q);
  }
}

void Tracker::CheckTurnedClusters(const Eigen::Vector3d* points, TrackStep* step) {
  if (!(options_.cluster.max_turn_rad > 0) || cluster_checker_.num_clusters() == 0 ||
      !fit_.usable()) {
    return;
  }
  std::vector<int>& labels = fit_.labels();
  if (cluster_checker_.Find(fit_.SolvedKinematics(), fit_.q(), labels.data()) == 0) return;
  const int M = model_.num_markers();
  Eigen::VectorXd& q = fit_.q();
  for (size_t n = 0; n < cluster_checker_.turned().size(); ++n) {
    const int i = cluster_checker_.turned()[n];
    const bool at_limit = cluster_checker_.at_limit()[n] != 0;
    const ClusterChecker::Cluster& cluster = cluster_checker_.cluster(i);
    if (at_limit) {
      // On a limit is often a pose (a spine bent as far as the model lets
      // it); only a link the IK could not follow there is tried.
      double worst = 0;
      for (int m : cluster.markers) {
        if (labels[m] >= 0) worst = std::max(worst, fit_.residual()[m]);
      }
      if (!(worst > options_.swap.link_residual_fraction * OutlierLimit())) continue;
    }
    q_before_swap_ = q;
    std::copy(labels.begin(), labels.end(), labels_before_swap_.begin());
    const double rms_before = fit_.LabeledRmsResidual();
    if (!cluster_checker_.Propose(i, fit_.SolvedKinematics(), points, at_limit, labels.data())) {
      continue;
    }
    // The chain below the reference solved from rest and pulled there: the
    // prediction holds it turned.
    cluster_prior_ = prior_;
    for (int l : cluster.chain_links) {
      const Link& link = model_.link(l);
      q.segment(link.first_dof, link.num_dof) = rest_.segment(link.first_dof, link.num_dof);
      cluster_prior_.segment(link.first_dof, link.num_dof) =
          rest_.segment(link.first_dof, link.num_dof);
    }
    fit_.SetTargets(points);
    fit_.Solve(cluster_prior_);
    const bool keep =
        fit_.usable() &&
        cluster_checker_.Turn(i, fit_.SolvedKinematics()) <= options_.cluster.max_turn_rad &&
        fit_.LabeledRmsResidual() <= (at_limit
                                          ? options_.cluster.limit_fit_fraction * rms_before
                                          : std::max(options_.cluster.fit_rise * rms_before,
                                                     rms_before + options_.cluster.fit_slack_m));
    if (!keep) {
      std::copy(labels_before_swap_.begin(), labels_before_swap_.end(), labels.begin());
      q = q_before_swap_;
      fit_.SetTargets(points);
      fit_.Solve(prior_);
      continue;
    }
    ++step->num_clusters_fixed;
    step->cluster_fixed_link = cluster.link;
    for (int m = 0; m < M; ++m) exchanged_[m] |= labels[m] != labels_before_swap_[m] ? 1 : 0;
    // The prediction and the history held the chain turned: hold them at
    // the new pose. Only the chain: other joints the re-solve moved were
    // right in the history (holding them too sent CMU 85_02 seed 1 into a
    // 6-frame hand swap right after a left foot turned at the start).
    for (int l : cluster.chain_links) {
      const Link& link = model_.link(l);
      if (link.num_dof == 0) continue;
      history_.Hold(link.first_dof, link.num_dof, q);
      prior_.segment(link.first_dof, link.num_dof) = q.segment(link.first_dof, link.num_dof);
    }
  }
}

void Tracker::HoldThinlySeenBallJoints() {
  // Labeled markers per subtree; parents come before children.
  std::fill(subtree_labeled_.begin(), subtree_labeled_.end(), 0);
  std::fill(subtree_hidden_long_.begin(), subtree_hidden_long_.end(), 0);
  const std::vector<int>& labels = fit_.labels();
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels[m] >= 0) {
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

}  // namespace mc
