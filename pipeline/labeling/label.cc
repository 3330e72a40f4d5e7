#include "pipeline/labeling/label.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/kinematics/kinematics.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "pipeline/labeling/backward_run.h"
#include "pipeline/labeling/trial_labels.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

bool ParseUpAxis(const std::string& text, Eigen::Vector3d* up) {
  const bool negative = !text.empty() && text[0] == '-';
  const std::string axis = negative ? text.substr(1) : text;
  int k = axis == "x" ? 0 : axis == "y" ? 1 : axis == "z" ? 2 : -1;
  if (k < 0) return false;
  *up = Eigen::Vector3d::Zero();
  (*up)[k] = negative ? -1.0 : 1.0;
  return true;
}

bool ParseStartMode(const std::string& text, StartMode* mode) {
  if (text == "auto") {
    *mode = StartMode::kAuto;
  } else if (text == "default") {
    *mode = StartMode::kDefault;
  } else {
    return false;
  }
  return true;
}

void LabelOptions::Validate() const {
  if (input_path.empty()) throw UsageError("mc-label: the input points file is missing");
  if (model_path.empty()) throw UsageError("mc-label: --model SUBJECT.yaml is missing");
  if (output_path.empty()) throw UsageError("mc-label: -o OUTPUT.labels.h5 is missing");
  Eigen::Vector3d up;
  if (!up_axis.empty() && !ParseUpAxis(up_axis, &up)) {
    throw UsageError("--up must be one of x, y, z, -x, -y, -z (got '" + up_axis + "')");
  }
  if (threads < 1) throw UsageError("--threads must be at least 1");
  // Each throws OptionsError, a UsageError naming the options and field.
  tracker.Validate();
  start.Validate();
  rewind_options.Validate();
  track_check_options.Validate();
}

std::string LabelSummary::Report() const {
  std::ostringstream out;
  const int64_t marker_frames = frames * markers;
  out << "mc-label: " << frames << " frames, " << markers << " markers, " << dof << " DOF, "
      << points << " points; labeled " << labeled_marker_frames << " marker-frames ("
      << (marker_frames > 0 ? 100.0 * labeled_marker_frames / marker_frames : 0.0)
      << " %), tracked frames " << tracked_frames << " (backwards " << backward_frames << ")\n";
  out << "mc-label: rewind " << rewind_windows << " poorly tracked windows, " << rewind_frames_run
      << " frames labeled again backwards, " << rewind_frames_relabeled << " relabeled ("
      << rewind_seconds << " s)\n";
  out << "mc-label: track check " << track_check.tracks << " point tracks, labels added "
      << track_check.added << ", exchanged " << track_check.exchanged << ", removed "
      << track_check.removed << " in " << track_check.frames_changed << " frames; "
      << track_check.rigid_decided
      << " marker-frames several tracks wanted decided by the rigid geometry, "
      << track_check.cluster_decided << " more with the other contested markers of their link; "
      << track_check.rounds << " rounds (" << track_check_seconds << " s)\n";
  out << "mc-label: starts " << starts << " of " << start_attempts << " searches";
  if (fallback_start_frame >= 0)
    out << " (none accepted: started at frame " << fallback_start_frame
        << (fallback_tries > 1
                ? ", the best whose tracking held, of " + std::to_string(fallback_tries) + " tried"
                : std::string(", the best"))
        << ")";
  out << ", losses " << losses << ", outlier labels dropped " << dropped << ", re-acquired "
      << reacquired << ", exchanged " << exchanged << ", swaps fixed " << swaps_fixed
      << ", turned clusters fixed " << clusters_fixed;
  // Which links, and from when: the frames to look at first.
  bool any_cluster = false;
  for (size_t l = 0; l < clusters_fixed_by_link.size(); ++l) {
    if (clusters_fixed_by_link[l] == 0) continue;
    out << (any_cluster ? ", " : " (") << link_names[l] << " " << clusters_fixed_by_link[l]
        << " from frame " << cluster_first_fixed_frame[l];
    any_cluster = true;
  }
  if (any_cluster) out << ")";
  out << "; predictor wins";
  for (size_t p = 0; p < predictor_wins.size(); ++p) {
    out << " " << predictor_names[p] << " " << predictor_wins[p];
  }
  out << "\nmc-label: " << (seconds > 0 ? frames / seconds : 0.0) << " frames/s (" << seconds
      << " s, of which start searches " << start_seconds << " s), IK iterations/frame "
      << (tracked_frames > 0 ? static_cast<double>(ik_iterations) / tracked_frames : 0.0);
  return out.str();
}

LabelSummary LabelPoints(const Model& model, const PointsData& points, const Eigen::Vector3d& up,
                         const LabelOptions& options, LabelsData* labels) {
  const auto begin_time = std::chrono::steady_clock::now();
  const int64_t T = points.num_frames();
  const int M = model.num_markers();
  const int D = model.num_dof();
  LabelSummary summary;
  summary.frames = T;
  summary.markers = M;
  summary.dof = D;
  summary.points = points.num_points();
  summary.predictor_wins.assign(options.tracker.predictors.size(), 0);
  summary.clusters_fixed_by_link.assign(model.num_links(), 0);
  summary.cluster_first_fixed_frame.assign(model.num_links(), -1);
  for (int l = 0; l < model.num_links(); ++l) summary.link_names.push_back(model.link(l).name);
  for (const PredictorSpec& s : options.tracker.predictors)
    summary.predictor_names.push_back(s.Name());

  int max_points = 1;
  for (int64_t t = 0; t < T; ++t) {
    max_points = std::max<int>(max_points, static_cast<int>(points.Points(t).size()));
  }
  StartOptions start_options = options.start;
  start_options.search_heading = options.start_mode == StartMode::kAuto;
  StartSearch search(model, start_options, up, options.threads, max_points);
  Tracker forward(model, options.tracker, max_points);
  Tracker backward(model, options.tracker, max_points);
  TrialLabels arrays(T, M, D);

  int weighted = 0;
  for (int m = 0; m < M; ++m) weighted += model.marker(m).weight > 0 ? 1 : 0;
  const int min_points_to_start =
      std::max(options.tracker.ik.min_markers,
               static_cast<int>(std::ceil(start_options.min_fraction * weighted)));

  auto record = [&](const TrackStep& step, int64_t t) {
    arrays.tracked[t] = 1;
    arrays.rms_residual_m[t] = static_cast<float>(step.rms_residual_m);
    summary.dropped += step.num_dropped;
    summary.reacquired += step.num_reacquired;
    summary.exchanged += step.num_exchanged;
    summary.relabeled += step.num_relabeled;
    summary.swaps_fixed += step.num_swaps_fixed;
    summary.clusters_fixed += step.num_clusters_fixed;
    if (step.cluster_fixed_link >= 0) {
      const int l = step.cluster_fixed_link;
      int64_t& first = summary.cluster_first_fixed_frame[l];
      if (summary.clusters_fixed_by_link[l]++ == 0 || t < first) first = t;
    }
    summary.ik_iterations += step.ik_iterations;
    if (step.predictor >= 0) ++summary.predictor_wins[step.predictor];
  };

  // Frames [pending_from, ...) wait for a backward pass: it starts once the
  // forward tracker has run kSettleFrames past its start (its history is then
  // full and a rough start pose has converged), from that frame's pose, and
  // runs down to pending_from. A frame both passes labeled keeps the pass
  // with more labels (the backward one on a tie: it started settled).
  constexpr int64_t kSettleFrames = 12;
  constexpr int64_t kFallbackSpacing = 2 * kSettleFrames;
  int64_t pending_from = 0;  // -1: nothing waits
  int64_t settle_at = -1;    // the frame whose pose seeds the pending pass
  std::vector<uint8_t> from_backward(T, 0);
  BackwardRun backward_run(model, &backward);
  auto run_backward = [&](int64_t seed_frame) {
    if (!options.backward || pending_from < 0 || pending_from >= seed_frame) return;
    // The frames after the seed are not tracked yet: its history is the
    // forward poses before it, mirrored (backward_run.h).
    backward_run.Run(
        points, MirroredHistory(model, arrays, seed_frame, static_cast<int>(kSettleFrames / 2)),
        seed_frame, pending_from, [&](int64_t b, const TrackStep& back) {
          if (back.lost) {
            // The stretch that lost it is not trusted where it alone labeled.
            for (int64_t c = b; c < std::min(seed_frame, b + options.tracker.lost_frames); ++c) {
              if (from_backward[c]) arrays.Clear(c), from_backward[c] = 0;
            }
            return false;
          }
          if (!arrays.tracked[b] || back.num_labeled >= arrays.Labeled(b)) {
            if (!arrays.tracked[b]) from_backward[b] = 1;
            arrays.Set(b, backward_run.view(), back.rms_residual_m);
            record(back, b);
            ++summary.backward_frames;
          }
          return true;
        });
    pending_from = -1;
    settle_at = -1;
  };

  int failed_attempts = 0;
  int64_t next_attempt = 0;
  int best_explained = 0;
  double start_seconds = 0;
  // The best searches that were not accepted: where no frame is (a subject
  // crouched in starting blocks, a C3D whose own unlabeled trajectories
  // double the points), tracking starts from one (the fallback below). The
  // best few, from frames at least kFallbackSpacing apart (neighbouring
  // frames give the same start), best first (most markers, then lowest RMS).
  struct Candidate {
    StartResult search;
    int64_t frame = -1;
  };
  std::vector<Candidate> fallbacks;
  auto better = [](const StartResult& a, const StartResult& b) {
    return a.explained > b.explained || (a.explained == b.explained && a.rms_m < b.rms_m);
  };
  auto offer_fallback = [&](const StartResult& found, int64_t t) {
    for (Candidate& c : fallbacks) {
      if (std::abs(c.frame - t) >= kFallbackSpacing) continue;
      if (better(found, c.search)) c = {found, t};
      std::stable_sort(
          fallbacks.begin(), fallbacks.end(),
          [&](const Candidate& a, const Candidate& b) { return better(a.search, b.search); });
      return;
    }
    fallbacks.push_back({found, t});
    std::stable_sort(
        fallbacks.begin(), fallbacks.end(),
        [&](const Candidate& a, const Candidate& b) { return better(a.search, b.search); });
    if (static_cast<int>(fallbacks.size()) > start_options.fallback_tries) fallbacks.pop_back();
  };
  bool fallback_rejected = false;
  // Tracks forwards from frame `first`; forced: start there at *forced
  // without a search.
  auto track_from = [&](int64_t first, const Eigen::VectorXd* forced) {
    for (int64_t t = first; t < T; ++t) {
      const IndexRange range = points.Points(t);
      const Eigen::Vector3d* frame_points = points.position.data() + range.begin;
      const int n = static_cast<int>(range.size());
      if (forced != nullptr && t == first) {
        ++summary.starts;
        forward.Start(*forced);
        if (pending_from < 0) pending_from = t;
        settle_at = t + kSettleFrames;
      } else if (!forward.tracking()) {
        if (t < next_attempt || n < min_points_to_start) continue;
        const auto search_begin = std::chrono::steady_clock::now();
        const StartResult found = search.Find(frame_points, n);
        start_seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - search_begin).count();
        ++summary.start_attempts;
        best_explained = std::max(best_explained, found.explained);
        if (!found.accepted) {
          offer_fallback(found, t);
          // Searches are costly: after ten failures try only every few frames
          // (the backward pass from the next start fills the frames skipped).
          ++failed_attempts;
          next_attempt = t + 1 + std::min(failed_attempts / 10, 9);
          continue;
        }
        failed_attempts = 0;
        ++summary.starts;
        forward.Start(found.q);
        if (pending_from < 0) pending_from = t;
        settle_at = t + kSettleFrames;
      }
      const TrackStep step = forward.Step(frame_points, n, arrays.View(t));
      record(step, t);
      if (step.lost) {
        ++summary.losses;
        const int64_t lost_first = std::max<int64_t>(0, t - options.tracker.lost_frames + 1);
        for (int64_t c = lost_first; c <= t; ++c) arrays.Clear(c);
        if (pending_from < 0 || pending_from > lost_first) pending_from = lost_first;
        settle_at = -1;
        next_attempt = t + 1;
        continue;
      }
      if (t == settle_at || (t == T - 1 && settle_at >= 0)) run_backward(t);
    }
  };
  track_from(0, nullptr);
  // No search was accepted: start at the frame where the subject was found
  // best, track on from there and label backwards to the first frame. Kept
  // only when the tracking confirms it: a start on the wrong points labels
  // ghosts and leaves half the markers out, and is not written; then the
  // next best frame is tried (pycgm's movement trial, where Vicon's own
  // unlabeled trajectories lie 35-136 mm from the markers: seed 2's best
  // search, 17 of 39 markers at frame 7, tracks 43 % of them a frame; the
  // one at frame 67, as good, is confirmed).
  if (summary.starts == 0) {
    const LabelSummary before = summary;
    int tries = 0;
    for (const Candidate& candidate : fallbacks) {
      if (candidate.search.explained < options.tracker.ik.min_markers ||
          candidate.search.explained < start_options.fallback_fraction * weighted)
        break;
      MC_LOG(kInfo) << "mc-label: no start search explained " << start_options.min_fraction * 100
                    << " % of the markers; starting at frame " << candidate.frame
                    << ", where one explained " << candidate.search.explained << " of " << weighted;
      summary.fallback_start_frame = candidate.frame;
      summary.fallback_tries = ++tries;
      pending_from = 0;
      failed_attempts = 0;
      next_attempt = 0;
      track_from(candidate.frame, &candidate.search.q);
      int64_t labeled = 0, frames = 0;
      for (int64_t t = 0; t < T; ++t) {
        if (!arrays.tracked[t]) continue;
        labeled += arrays.Labeled(t);
        ++frames;
      }
      fallback_rejected = labeled < start_options.confirm_fraction * weighted * frames;
      if (!fallback_rejected) break;
      MC_LOG(kInfo) << "mc-label: tracking from frame " << candidate.frame << " labeled "
                    << (frames > 0 ? 100.0 * labeled / (static_cast<double>(weighted) * frames) : 0)
                    << " % of the markers per frame, under " << start_options.confirm_fraction * 100
                    << " %: not kept";
      for (int64_t t = 0; t < T; ++t) arrays.Clear(t);
      std::fill(from_backward.begin(), from_backward.end(), 0);
      const int searched = summary.start_attempts;
      summary = before;
      summary.start_attempts = searched;
      summary.fallback_tries = tries;
    }
  }
  summary.start_seconds = start_seconds;

  if (options.rewind) {
    const auto rewind_begin = std::chrono::steady_clock::now();
    Rewinder rewinder(model, options.rewind_options, options.tracker, &backward, max_points);
    const RewindSummary rewound =
        rewinder.Run(points, rewinder.FindPoorWindows(points, arrays), &arrays);
    summary.rewind_windows = rewound.windows;
    summary.rewind_frames_run = rewound.frames_run;
    summary.rewind_frames_relabeled = rewound.frames_relabeled;
    summary.rewind_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - rewind_begin).count();
  }

  if (options.track_check) {
    const auto check_begin = std::chrono::steady_clock::now();
    summary.track_check = CheckAlongPointTracks(model, points, options.track_check_options,
                                                options.tracker.ik, &arrays);
    summary.track_check_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - check_begin).count();
  }

  int64_t tracked = 0;
  for (int64_t t = 0; t < T; ++t) tracked += arrays.tracked[t];
  if (tracked == 0) {
    std::ostringstream problem;
    problem << "the subject never appears: in no frame do the points fit model '" << model.name
            << "' (" << summary.start_attempts << " searches; at best " << best_explained << " of "
            << weighted << " markers within " << start_options.accept_gate_m * 1e3
            << " mm of a point, " << min_points_to_start << " needed, or "
            << std::max(options.tracker.ik.min_markers,
                        static_cast<int>(std::ceil(start_options.fallback_fraction * weighted)))
            << " at the best frame"
            << (fallback_rejected ? ", where tracking from it labeled too few markers" : "") << ")";
    throw InputError(options.input_path, "/points", problem.str(),
                     "check that the points file and the model (and marker set) belong to the "
                     "same trial and subject, and that the points are in metres");
  }

  // The labels file.
  labels->trial = points.trial;
  labels->marker_names.clear();
  for (const Marker& marker : model.markers()) labels->marker_names.push_back(marker.name);
  labels->num_frames = static_cast<int>(T);
  labels->position.assign(static_cast<size_t>(T) * M * 3, kNaN);
  labels->confidence = arrays.confidence;
  labels->flags = arrays.flags;
  labels->point_index = arrays.point_of_marker;
  labels->tracking_pose = arrays.q;
  labels->tracking_dof = D;
  for (int64_t t = 0; t < T; ++t) {
    const IndexRange range = points.Points(t);
    for (int m = 0; m < M; ++m) {
      const int32_t p = arrays.point_of_marker[t * M + m];
      if (p < 0) continue;
      const Eigen::Vector3d& x = points.position[range.begin + p];
      double* out = &labels->position[3 * (t * M + m)];
      out[0] = x.x(), out[1] = x.y(), out[2] = x.z();
      ++summary.labeled_marker_frames;
    }
  }
  CollectUnlabeledPoints(points, labels);
  summary.tracked_frames = tracked;
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin_time).count();
  return summary;
}

void CollectUnlabeledPoints(const PointsData& points, LabelsData* labels) {
  const int M = labels->num_markers();
  labels->unlabeled_offsets.assign(1, 0);
  labels->unlabeled_position.clear();
  std::vector<uint8_t> used;
  for (int64_t t = 0; t < labels->num_frames; ++t) {
    const IndexRange range = points.Points(t);
    used.assign(range.size(), 0);
    for (int m = 0; m < M; ++m) {
      const int32_t p = labels->point_index[labels->Slot(t, m)];
      if (p >= 0 && p < range.size()) used[p] = 1;
    }
    for (int64_t i = 0; i < range.size(); ++i) {
      if (!used[i]) labels->unlabeled_position.push_back(points.position[range.begin + i]);
    }
    labels->unlabeled_offsets.push_back(static_cast<int64_t>(labels->unlabeled_position.size()));
  }
}

}  // namespace mc
