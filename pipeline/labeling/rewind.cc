#include "pipeline/labeling/rewind.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/util/options_check.h"
#include "core/util/statistics.h"
#include "formats/stage/labels_file.h"

namespace mc {
namespace {

// The backward run's history: the forward poses after the seed frame (they
// are its past), at most this many.
constexpr int kHistoryFrames = 5;

// With as many markers labeled, the other pass wins only with an RMS
// residual less than half: a hand's two markers on ball joints fit either
// way within ~0.2 mm (CMU 131_01, 20 markers: 0.9 took swapped hands).
constexpr double kTieRmsFraction = 0.5;

}  // namespace

void RewindOptions::Validate() const {
  Require(free_point_m > 0 && std::isfinite(free_point_m), "RewindOptions", "free_point_m",
          "must be > 0");
  Require(trace_gate_m >= 0 && std::isfinite(trace_gate_m), "RewindOptions", "trace_gate_m",
          "must be >= 0");
  Require(max_seed_search_frames >= 1, "RewindOptions", "max_seed_search_frames", "must be >= 1");
  Require(join_frames >= 0, "RewindOptions", "join_frames", "must be >= 0");
  Require(agree_frames >= 1, "RewindOptions", "agree_frames", "must be >= 1");
  Require(max_lead_frames >= 0, "RewindOptions", "max_lead_frames", "must be >= 0");
}

Rewinder::Rewinder(const Model& model, const RewindOptions& options,
                   const TrackerOptions& tracker_options, Tracker* tracker, int max_points)
    : model_(model),
      options_(options),
      tracker_options_(tracker_options),
      tracker_(tracker),
      ik_workspace_(model),
      targets_(model.num_markers(), 3),
      merged_q_(model.num_dof()),
      fk_(model),
      point_taken_(std::max(1, max_points)),
      added_(model.num_markers()),
      dof_seen_(model.num_dof()),
      tracing_(model.num_markers()),
      trace_point_(model.num_markers()),
      trace_step_(model.num_markers()),
      run_(model, tracker) {}

bool Rewinder::FirstIsBetter(int labeled_a, double rms_a, int labeled_b, double rms_b,
                             double outlier_limit_m) {
  if (labeled_a < labeled_b) return false;
  if (labeled_a > labeled_b) {
    // The labels it has more must not cost more residual than as many
    // outliers would: a run that labels a ghost too (one spin of a two-marker
    // foot fits it) bends the pose, its RMS three times the other's
    // (pycgm_movement: the right heel on a point 6 cm off).
    const double added_sse = labeled_a * rms_a * rms_a - labeled_b * rms_b * rms_b;
    return !(added_sse >= (labeled_a - labeled_b) * outlier_limit_m * outlier_limit_m);
  }
  if (labeled_a == 0) return false;
  return rms_a < kTieRmsFraction * rms_b;
}

void Rewinder::MarkPoorFrames(const PointsData& points, const TrialLabels& labels) {
  const int64_t T = labels.num_frames();
  const int M = model_.num_markers();
  poor_.assign(T, 0);
  std::fill(tracing_.begin(), tracing_.end(), 0);
  const double near2 = options_.free_point_m * options_.free_point_m;
  // Backwards, so that a re-acquired marker's point is followed back through
  // its gap.
  for (int64_t t = T - 1; t >= 0; --t) {
    if (!labels.tracked[t]) {
      std::fill(tracing_.begin(), tracing_.end(), 0);
      continue;
    }
    const int32_t* point_of_marker = &labels.point_of_marker[t * M];
    const IndexRange range = points.Points(t);
    const int n = static_cast<int>(range.size());
    const Eigen::Vector3d* frame_points = points.position.data() + range.begin;
    std::fill_n(point_taken_.begin(), n, 0);
    int unlabeled = 0;
    for (int m = 0; m < M; ++m) {
      if (point_of_marker[m] >= 0) {
        point_taken_[point_of_marker[m]] = 1;
      } else if (model_.marker(m).weight > 0) {
        ++unlabeled;
      }
    }
    auto nearest_free = [&](const Eigen::Vector3d& x, double* distance2) {
      int nearest = -1;
      *distance2 = std::numeric_limits<double>::infinity();
      for (int p = 0; p < n; ++p) {
        const double d2 = (frame_points[p] - x).squaredNorm();
        if (!point_taken_[p] && d2 < *distance2) *distance2 = d2, nearest = p;
      }
      return nearest;
    };
    if (unlabeled > 0 && n > labels.Labeled(t)) {
      ForwardKinematics(
          model_, Eigen::Map<const Eigen::VectorXd>(&labels.q[t * labels.dof], labels.dof), &fk_);
      for (int m = 0; m < M; ++m) {
        if (point_of_marker[m] >= 0 || model_.marker(m).weight <= 0) continue;
        double d2 = 0;
        if (nearest_free(fk_.marker_in_world[m], &d2) >= 0 && d2 < near2) poor_[t] = 1;
        if (!tracing_[m]) continue;
        const Eigen::Vector3d expected = trace_point_[m] + trace_step_[m];
        const double gate = options_.trace_gate_m + 0.5 * trace_step_[m].norm();
        const int p = nearest_free(expected, &d2);
        if (p >= 0 && d2 < gate * gate) {
          poor_[t] = 1;
          trace_step_[m] = frame_points[p] - trace_point_[m];
          trace_point_[m] = frame_points[p];
        } else {
          tracing_[m] = 0;
        }
      }
    } else {
      // No free point here: every trace ends (labeled markers restart below).
      std::fill(tracing_.begin(), tracing_.end(), 0);
    }
    // A labeled marker starts a trace where it was re-acquired (the step:
    // its motion from the frame after, extrapolated backwards).
    for (int m = 0; m < M; ++m) {
      const int32_t p = point_of_marker[m];
      if (p < 0) continue;
      const Eigen::Vector3d& x = frame_points[p];
      const bool after = t + 1 < T && labels.point_of_marker[(t + 1) * M + m] >= 0;
      trace_step_[m] =
          after ? Eigen::Vector3d(x - points.position[points.Points(t + 1).begin +
                                                      labels.point_of_marker[(t + 1) * M + m]])
                : Eigen::Vector3d::Zero();
      trace_point_[m] = x;
      tracing_[m] = (labels.flags[t * M + m] & kLabelReacquired) != 0;
    }
  }
}

int64_t Rewinder::SeedFrame(const TrialLabels& labels, int64_t last) const {
  const int M = model_.num_markers();
  const int64_t end = std::min(labels.num_frames(), last + 1 + options_.max_seed_search_frames);
  for (int64_t t = last + 1; t < end; ++t) {
    if (!labels.tracked[t]) return -1;
    if (poor_[t]) continue;
    bool settled = true;
    for (int m = 0; m < M && settled; ++m) {
      settled = (labels.flags[t * M + m] & (kLabelReacquired | kLabelRelabeled)) == 0;
    }
    if (settled) return t;
  }
  return last + 1 < labels.num_frames() && labels.tracked[last + 1] ? last + 1 : -1;
}

std::vector<RewindWindow> Rewinder::FindPoorWindows(const PointsData& points,
                                                    const TrialLabels& labels) {
  MarkPoorFrames(points, labels);
  std::vector<RewindWindow> windows;
  for (int64_t t = 0; t < labels.num_frames(); ++t) {
    if (!poor_[t]) continue;
    if (!windows.empty() && t - windows.back().last <= options_.join_frames + 1) {
      windows.back().last = t;
    } else {
      windows.push_back({t, t});
    }
  }
  return windows;
}

RewindSummary Rewinder::Run(const PointsData& points, const std::vector<RewindWindow>& windows,
                            TrialLabels* labels) {
  RewindSummary summary;
  replaced_.assign(labels->num_frames(), 0);
  // The outlier limit as the tracker sets it, from the whole trial's median RMS.
  std::vector<float> rms;
  for (float r : labels->rms_residual_m) {
    if (std::isfinite(r)) rms.push_back(r);
  }
  double median_rms = 0;
  if (!rms.empty()) median_rms = MedianInPlace(std::span(rms));
  limit_m_ = std::max(tracker_options_.outlier_min_m, tracker_options_.outlier_ratio * median_rms);
  // The last window first: a run that reaches past its window into the one
  // before leaves that window's seed frame labeled the better way.
  for (auto w = windows.rbegin(); w != windows.rend(); ++w) {
    const int64_t seed = SeedFrame(*labels, w->last);
    if (seed < 0) continue;
    ++summary.windows;
    RewindFrom(points, seed, w->first, labels, &summary);
  }
  RecomputeReacquiredFlags(replaced_, labels);
  return summary;
}

void Rewinder::RewindFrom(const PointsData& points, int64_t seed, int64_t first,
                          TrialLabels* labels, RewindSummary* summary) {
  const int M = model_.num_markers();
  // Its history: the forward poses after the seed (backward_run.h).
  FollowingHistory(*labels, seed, kHistoryFrames, &history_);
  // Frames no pass tracked stay so (a start search found nothing there, or
  // tracking was lost): the run stops at the first.
  int64_t last = seed;
  while (last - 1 >= 0 && last - 1 >= first - options_.max_lead_frames &&
         labels->tracked[last - 1]) {
    --last;
  }
  const FrameLabelsView& run = run_.view();
  int agreeing = 0;
  run_.Run(points, history_, seed, last, [&](int64_t t, const TrackStep& step) {
    ++summary->frames_run;
    if (step.lost) return false;
    run_rms_ = step.rms_residual_m;
    const bool same =
        std::equal(run.point_of_marker, run.point_of_marker + M, &labels->point_of_marker[t * M]);
    bool changed = false;
    if (!same) {
      changed = MergeAdditions(points, t, labels);
      if (!changed && FirstIsBetter(step.num_labeled, run_rms_, labels->Labeled(t),
                                    labels->rms_residual_m[t], limit_m_)) {
        labels->Set(t, run, run_rms_);
        changed = true;
      }
    }
    if (changed && !replaced_[t]) ++summary->frames_relabeled;
    if (changed) replaced_[t] = 1;
    if (t < first) {
      agreeing = same ? agreeing + 1 : 0;
      if (agreeing >= options_.agree_frames) return false;
    }
    return true;
  });
}

bool Rewinder::MergeAdditions(const PointsData& points, int64_t t, TrialLabels* labels) {
  const int M = model_.num_markers();
  const int D = model_.num_dof();
  const FrameLabelsView& run_view = run_.view();
  int32_t* point_of_marker = &labels->point_of_marker[t * M];
  const IndexRange range = points.Points(t);
  std::fill_n(point_taken_.begin(), range.size(), 0);
  for (int m = 0; m < M; ++m) {
    if (point_of_marker[m] >= 0) point_taken_[point_of_marker[m]] = 1;
  }
  int added = 0;
  for (int m = 0; m < M; ++m) {
    const int32_t run = run_view.point_of_marker[m];
    added_[m] = point_of_marker[m] < 0 && run >= 0 && !point_taken_[run];
    if (added_[m]) ++added, point_taken_[run] = 1;
    const int32_t p = added_[m] ? run : point_of_marker[m];
    if (p >= 0) {
      targets_.row(m) = points.position[range.begin + p].transpose();
    } else {
      targets_.row(m).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  if (added == 0) return false;
  bool differs = false;
  for (int m = 0; m < M && !differs; ++m) {
    differs = point_of_marker[m] >= 0 && run_view.point_of_marker[m] != point_of_marker[m];
  }
  if (!differs) {
    // The run labels what the forward pass did, and more.
    labels->Set(t, run_.view(), run_rms_);
    return true;
  }
  // The passes hold some markers differently (an ambiguous pair): the
  // forward labels are kept, solved from the forward pose with the run's
  // values for the DOF none of them sees (the lost limb's), else from the
  // run's pose; the better solve counts.
  std::fill(dof_seen_.begin(), dof_seen_.end(), 0);
  for (int m = 0; m < M; ++m) {
    if (point_of_marker[m] < 0) continue;
    for (int d : model_.LinkSupport(model_.marker(m).link)) dof_seen_[d] = 1;
  }
  for (int d = 0; d < D; ++d) merged_q_[d] = dof_seen_[d] ? labels->q[t * D + d] : run_view.q[d];
  SolveMarkerIk(model_, tracker_options_.ik, targets_, merged_q_, &merged_q_, &ik_workspace_,
                &ik_summary_);
  if (!ik_summary_.IsSolutionUsable() || ik_summary_.max_residual_m > limit_m_) {
    merged_q_ = Eigen::Map<const Eigen::VectorXd>(run_view.q, D);
    SolveMarkerIk(model_, tracker_options_.ik, targets_, merged_q_, &merged_q_, &ik_workspace_,
                  &ik_summary_);
  }
  if (!ik_summary_.IsSolutionUsable() || ik_summary_.max_residual_m > limit_m_) return false;
  for (int m = 0; m < M; ++m) {
    if (!added_[m]) continue;
    point_of_marker[m] = run_view.point_of_marker[m];
    labels->flags[t * M + m] = run_view.flags[m];
    labels->confidence[t * M + m] = run_view.confidence[m];
  }
  std::copy_n(merged_q_.data(), D, &labels->q[t * D]);
  labels->rms_residual_m[t] = static_cast<float>(ik_summary_.rms_residual_m);
  return true;
}

}  // namespace mc
