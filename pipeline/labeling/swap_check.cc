#include "pipeline/labeling/swap_check.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/kinematics/kinematics.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The hash of labeled points: cells of twice the smallest gate, as the
// assignment's (assignment.cc).
constexpr double kCellGates = 2.0;
// Below this many markers a scan of every partner costs less than the hash.
constexpr int kHashFromMarkers = 64;

}  // namespace

SwapChecker::SwapChecker(const Model& model)
    : num_markers_(model.num_markers()),
      trial_q_(model.num_dof()),
      current_q_(model.num_dof()),
      rest_(model.DefaultPose()),
      jump_(model.num_dof()),
      prior_near_rest_(model.num_dof()) {
  for (int m = 0; m < num_markers_; ++m) marker_link_.push_back(model.marker(m).link);
  summary_.message.reserve(512);  // the solver's log line: no allocation per call
  const size_t M = num_markers_;
  pairs_.resize(std::max<size_t>(1, M * (M - 1) / 2));
  labeled_point_.resize(M);
  fit_poor_.resize(M);
  poor_markers_.resize(M);
  near_markers_.resize(M + 1);  // a gather writes one past the last
  labeled_hash_.Reserve(static_cast<int>(M));
}

int SwapChecker::FindPairs(const Eigen::Vector3d* predicted, const double* gate_m,
                           const int* point_of_marker, const Eigen::Vector3d* points,
                           double max_extra_cost, const double* residual_m,
                           double link_residual_m) {
  num_pairs_ = 0;
  // Per marker: its point (NaN when it has none, so the hash leaves it out)
  // and whether its fit is poor.
  int num_poor = 0;
  double cell = std::numeric_limits<double>::infinity();
  for (int m = 0; m < num_markers_; ++m) {
    const int p = point_of_marker[m];
    labeled_point_[m] = p >= 0 ? points[p] : Eigen::Vector3d::Constant(kNaN);
    fit_poor_[m] = residual_m != nullptr && residual_m[m] > link_residual_m;
    if (fit_poor_[m]) poor_markers_[num_poor++] = m;
    if (p >= 0 && gate_m[m] > 0) cell = std::min(cell, gate_m[m]);
  }
  if (!std::isfinite(cell)) return 0;
  const bool use_hash = num_markers_ >= kHashFromMarkers;
  if (use_hash) labeled_hash_.Build(labeled_point_.data(), num_markers_, kCellGates * cell);
  auto consider = [&](int a, int b) {
    const int pa = point_of_marker[a], pb = point_of_marker[b];
    if (pb < 0 || !(gate_m[b] > 0)) return;
    const double ga2 = gate_m[a] * gate_m[a];
    // A pair on one link (its rigid fit tells, whatever the gates say:
    // the prediction may come from frames that held the swap), or one
    // ambiguous one way only (a hand turned to fit a wrist marker on the
    // finger's point keeps the finger's prediction on the wrist's point,
    // the wrist's own far off), is tried only when the fit is poor.
    const bool poor = residual_m != nullptr &&
                      std::max(residual_m[a], residual_m[b]) > link_residual_m &&
                      (points[pa] - points[pb]).squaredNorm() <
                          kMaxResidualPairDistanceM * kMaxResidualPairDistanceM;
    const bool same_link = marker_link_[a] == marker_link_[b];
    if (same_link && !poor) return;
    const double cross_a = (points[pb] - predicted[a]).squaredNorm() / ga2;
    if (cross_a >= 1 && !poor) return;
    const double gb2 = gate_m[b] * gate_m[b];
    const double cross_b = (points[pa] - predicted[b]).squaredNorm() / gb2;
    if (cross_b >= 1 && (!poor || (cross_a >= 1 && !same_link))) return;
    const double extra = cross_a + cross_b - (points[pa] - predicted[a]).squaredNorm() / ga2 -
                         (points[pb] - predicted[b]).squaredNorm() / gb2;
    if (same_link || cross_a >= 1 || cross_b >= 1) {
      pairs_[num_pairs_++] = {true, extra, {a, b}};
    } else if (extra <= max_extra_cost) {
      pairs_[num_pairs_++] = {false, extra, {a, b}};
    }
  };
  for (int a = 0; a < num_markers_; ++a) {
    if (point_of_marker[a] < 0 || !(gate_m[a] > 0)) continue;
    if (fit_poor_[a]) {
      for (int b = a + 1; b < num_markers_; ++b) consider(a, b);
      continue;
    }
    // Without a poor fit on either side a pair needs b's point within a's
    // gate (cross_a < 1): those markers from the hash, merged in marker
    // order with the poorly fitting ones, so the pairs come in the order a
    // scan of every b gives.
    const Eigen::Vector3d& centre = predicted[a];
    const double ga2 = gate_m[a] * gate_m[a];
    if (!use_hash) {
      for (int b = a + 1; b < num_markers_; ++b) {
        if (fit_poor_[b] || (labeled_point_[b] - centre).squaredNorm() < ga2) consider(a, b);
      }
      continue;
    }
    int found = 0;
    labeled_hash_.ForEachNear(centre, gate_m[a], [&](int b, const Eigen::Vector3d& x, bool in) {
      near_markers_[found] = b;
      found += in & ((x - centre).squaredNorm() < ga2) & (b > a) & !fit_poor_[b];
    });
    std::sort(near_markers_.begin(), near_markers_.begin() + found);
    int i = 0, j = std::upper_bound(poor_markers_.begin(), poor_markers_.begin() + num_poor, a) -
                   poor_markers_.begin();
    while (i < found || j < num_poor) {
      if (j == num_poor || (i < found && near_markers_[i] < poor_markers_[j])) {
        consider(a, near_markers_[i++]);
      } else {
        consider(a, poor_markers_[j++]);
      }
    }
  }
  std::sort(pairs_.begin(), pairs_.begin() + num_pairs_, [](const Pair& x, const Pair& y) {
    return x.by_residual != y.by_residual ? y.by_residual : x.extra_cost < y.extra_cost;
  });
  return num_pairs_;
}

bool SwapChecker::PriorNearRest(const Model& model, const SwapCheckOptions& options,
                                const Eigen::VectorXd& prior, const Eigen::VectorXd& a,
                                const Eigen::VectorXd& b) {
  // Tangent differences: rotation vectors compare as rotations.
  Difference(model, a, b, jump_);
  prior_near_rest_ = prior;
  bool any = false;
  for (int l = 0; l < model.num_links(); ++l) {
    const Link& link = model.link(l);
    if (link.num_dof == 0 || link.parent < 0) continue;  // the root's place is no jump
    if (jump_.segment(link.first_dof, link.num_dof).cwiseAbs().maxCoeff() <= options.jump_rad) {
      continue;
    }
    prior_near_rest_.segment(link.first_dof, link.num_dof) =
        rest_.segment(link.first_dof, link.num_dof);
    any = true;
  }
  return any;
}

void SwapChecker::SetTargets(const Eigen::Vector3d* points, const int* point_of_marker, int a,
                             int b, MarkerPositions* targets) const {
  targets->row(a) = points[point_of_marker[a]].transpose();
  targets->row(b) = points[point_of_marker[b]].transpose();
}

int SwapChecker::Resolve(const Model& model, const MarkerIkOptions& ik,
                         const SwapCheckOptions& options, const Eigen::Vector3d* points,
                         const Eigen::VectorXd& prior, double current_cost, int* point_of_marker,
                         MarkerPositions* targets, Eigen::VectorXd* q, MarkerIkWorkspace* workspace,
                         uint8_t* exchanged) {
  auto moved = [&](int m) {
    for (int j = 0; j < num_kept_markers_; ++j) {
      if (kept_markers_[j] == m) return true;
    }
    return false;
  };
  num_kept_markers_ = 0;
  int kept = 0;
  // Each kind has its own budget: pairs found by a poor fit (often a fast
  // limb's, tried in vain) must not keep an ambiguous hand from its try.
  int budget[2] = {std::min(options.max_pairs, kMaxPairs),
                   std::min(options.max_residual_pairs, kMaxPairs)};
  for (int i = 0; i < num_pairs_ && budget[0] + budget[1] > 0; ++i) {
    int& left = budget[pairs_[i].by_residual ? 1 : 0];
    if (left == 0) continue;
    --left;
    const auto [a, b] = pairs_[i].markers;
    // A pair sharing a marker with an exchange kept is stale.
    if (moved(a) || moved(b)) continue;
    std::swap(point_of_marker[a], point_of_marker[b]);
    SetTargets(points, point_of_marker, a, b, targets);
    trial_q_ = prior;
    SolveMarkerIk(model, ik, *targets, prior, &trial_q_, workspace, &summary_);
    bool keep = false;
    if (summary_.IsSolutionUsable()) {
      double trial_cost = summary_.final_cost, cost = current_cost;
      // A pair on one link is judged by the fit alone (the rest pose tells
      // nothing about a rigid link's misfit).
      if (marker_link_[a] != marker_link_[b] &&
          PriorNearRest(model, options, prior, *q, trial_q_)) {
        SolveMarkerIk(model, ik, *targets, prior_near_rest_, &trial_q_, workspace, &summary_);
        trial_cost = summary_.final_cost;
        std::swap(point_of_marker[a], point_of_marker[b]);
        SetTargets(points, point_of_marker, a, b, targets);
        current_q_ = *q;
        SolveMarkerIk(model, ik, *targets, prior_near_rest_, &current_q_, workspace, &summary_);
        cost = summary_.final_cost;
        std::swap(point_of_marker[a], point_of_marker[b]);
        SetTargets(points, point_of_marker, a, b, targets);
      }
      keep = trial_cost < options.keep_below_fraction * cost;
    }
    if (keep) {
      // Later pairs compare against the exchange's own cost with the prior.
      SolveMarkerIk(model, ik, *targets, prior, &trial_q_, workspace, &summary_);
      current_cost = summary_.final_cost;
      *q = trial_q_;
      exchanged[a] = exchanged[b] = 1;
      kept_markers_[num_kept_markers_++] = a;
      kept_markers_[num_kept_markers_++] = b;
      ++kept;
      continue;
    }
    std::swap(point_of_marker[a], point_of_marker[b]);
    SetTargets(points, point_of_marker, a, b, targets);
  }
  return kept;
}

}  // namespace mc
