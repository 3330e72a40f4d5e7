#include "pipeline/subject/subject_from_points.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "core/kinematics/kinematics.h"
#include "core/util/error.h"
#include "core/util/json_object.h"
#include "core/util/json_text.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "core/util/statistics.h"
#include "pipeline/labeling/start.h"
#include "pipeline/subject/subject_links_only.h"

namespace mc {
namespace {

// The labeler's settings of round r: the loose schedule first, then label's.
LabelOptions RoundLabelOptions(const SubjectFromPointsOptions& options, int round) {
  LabelOptions label = options.label;
  const size_t r = static_cast<size_t>(round);
  if (r < options.loose_accept_gate_m.size()) {
    label.start.accept_gate_m = std::max(label.start.accept_gate_m, options.loose_accept_gate_m[r]);
    label.start.min_fraction = std::max(label.start.min_fraction, options.loose_min_fraction);
  }
  if (r < options.loose_gate_m.size()) {
    label.tracker.gate_m = std::max(label.tracker.gate_m, options.loose_gate_m[r]);
    label.tracker.max_gate_m = std::max(label.tracker.max_gate_m, 2 * label.tracker.gate_m);
  }
  if (r < options.loose_outlier_m.size()) {
    label.tracker.outlier_min_m = std::max(label.tracker.outlier_min_m, options.loose_outlier_m[r]);
  }
  label.threads = options.threads;
  return label;
}

int LooseRounds(const SubjectFromPointsOptions& options) {
  return static_cast<int>(std::max({options.loose_accept_gate_m.size(), options.loose_gate_m.size(),
                                    options.loose_outlier_m.size()}));
}

// The confident labels of a labeling as a calibration trial.
TrialMarkers ConfidentMarkers(const LabelsData& labels, int num_markers, const std::string& path,
                              double min_confidence, int64_t* count) {
  TrialMarkers trial;
  trial.path = path;
  trial.num_frames = labels.num_frames;
  trial.num_markers = num_markers;
  trial.positions.setConstant(static_cast<int64_t>(labels.num_frames) * num_markers, 3, NAN);
  for (int64_t i = 0; i < static_cast<int64_t>(labels.num_frames) * num_markers; ++i) {
    if (labels.point_index[i] < 0 || !(labels.confidence[i] >= min_confidence)) continue;
    trial.positions.row(i) = Eigen::Map<const Eigen::RowVector3d>(&labels.position[3 * i]);
    ++*count;
  }
  return trial;
}

int64_t CountLabeled(const LabelsData& labels) {
  return std::count_if(labels.point_index.begin(), labels.point_index.end(),
                       [](int32_t p) { return p >= 0; });
}

// Marker-frames whose point differs between two labelings of one trial
// (labeled in either).
int64_t CountChanged(const LabelsData& a, const LabelsData& b) {
  int64_t changed = 0;
  for (size_t i = 0; i < a.point_index.size(); ++i) {
    if ((a.point_index[i] >= 0 || b.point_index[i] >= 0) && a.point_index[i] != b.point_index[i])
      ++changed;
  }
  return changed;
}

std::string Mm(double metres) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", 1e3 * metres);
  return text;
}

// The markers whose labels changed most from the round before (debug log:
// what keeps a strict round from converging).
void LogChangedMarkers(const Model& model, const std::vector<LabelsData>& before,
                       const std::vector<LabelsData>& now, int round) {
  if (!LogEnabled(LogLevel::kDebug)) return;
  const int M = model.num_markers();
  std::vector<std::pair<int64_t, int>> changed(M);
  for (int m = 0; m < M; ++m) changed[m].second = m;
  for (size_t i = 0; i < now.size(); ++i) {
    for (size_t k = 0; k < now[i].point_index.size(); ++k) {
      const int32_t a = before[i].point_index[k], b = now[i].point_index[k];
      if ((a >= 0 || b >= 0) && a != b) ++changed[k % M].first;
    }
  }
  std::sort(changed.rbegin(), changed.rend());
  std::ostringstream line;
  for (int k = 0; k < std::min(M, 8) && changed[k].first > 0; ++k)
    line << " " << model.marker(changed[k].second).name << " " << changed[k].first;
  MC_LOG(kDebug) << "round " << round << ": changed labels by marker:" << line.str();
}

// Frames [begin, end) of `points` (positions only: the labeler reads no rays).
PointsData PointsWindow(const PointsData& points, int64_t begin, int64_t end) {
  PointsData window;
  window.trial = points.trial;
  window.trial.frame_index.assign(points.trial.frame_index.begin() + begin,
                                  points.trial.frame_index.begin() + end);
  window.offsets.assign(1, 0);
  for (int64_t t = begin; t < end; ++t) {
    const IndexRange r = points.Points(t);
    window.position.insert(window.position.end(), points.position.begin() + r.begin,
                           points.position.begin() + r.end);
    window.offsets.push_back(static_cast<int64_t>(window.position.size()));
  }
  const size_t n = window.position.size();
  window.residual_px.assign(n, 0.0f);
  window.ray_distance_m.assign(n, 0.0f);
  window.ray_offsets.assign(n + 1, 0);
  window.camera_ids = points.camera_ids;
  return window;
}

// Labels `windows` short windows spread evenly over the trial, each by its
// own start (the round-0 labeling, see start_windows): one LabelsData for
// the whole trial, unlabeled outside the windows. Throws the labeler's
// InputError when no window starts.
LabelSummary LabelWindows(const Model& model, const PointsTrial& trial, const LabelOptions& label,
                          int windows, int window_frames, LabelsData* labels,
                          std::vector<std::pair<int, int>>* labeled_windows) {
  const PointsData& points = *trial.points;
  const int64_t T = points.num_frames();
  const int M = model.num_markers();
  labels->trial = points.trial;
  labels->marker_names.clear();
  for (const Marker& marker : model.markers()) labels->marker_names.push_back(marker.name);
  labels->num_frames = static_cast<int>(T);
  labels->position.assign(static_cast<size_t>(T) * M * 3, NAN);
  labels->confidence.assign(static_cast<size_t>(T) * M, NAN);
  labels->flags.assign(static_cast<size_t>(T) * M, 0);
  labels->point_index.assign(static_cast<size_t>(T) * M, -1);
  labels->unlabeled_offsets.assign(T + 1, 0);
  labels->unlabeled_position.clear();
  labels->tracking_pose.clear();
  labels->tracking_dof = 0;
  LabelSummary total;
  std::string first_error;
  int started = 0;
  const int64_t length = std::min<int64_t>(window_frames, T);
  const int count = static_cast<int>(std::min<int64_t>(windows, std::max<int64_t>(1, T / length)));
  // A window is labeled only when the subject is found in its first frame:
  // the labeler would search frame after frame (a search is most of a
  // window's cost), and a pose that does not start is as well left out.
  int max_points = 1, weighted = 0;
  for (int64_t t = 0; t < T; ++t) max_points = std::max<int>(max_points, points.Points(t).size());
  for (const Marker& marker : model.markers()) weighted += marker.weight > 0;
  const int min_points = std::max(label.tracker.ik.min_markers,
                                  static_cast<int>(std::ceil(label.start.min_fraction * weighted)));
  StartSearch search(model, label.start, trial.up, label.threads, max_points);
  double screen_seconds = 0;
  for (int w = 0; w < count; ++w) {
    // Window w centred in the w-th of `count` equal parts of the trial.
    const int64_t begin =
        std::max<int64_t>(0, std::min(T - length, (2 * w + 1) * T / (2 * count) - length / 2));
    {
      const IndexRange r = points.Points(begin);
      if (r.size() < min_points) continue;
      const auto screen_begin = std::chrono::steady_clock::now();
      const StartResult found =
          search.Find(points.position.data() + r.begin, static_cast<int>(r.size()));
      screen_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - screen_begin).count();
      ++total.start_attempts;
      if (!found.accepted) {
        if (first_error.empty()) {
          first_error = "at best " + std::to_string(found.explained) + " of " +
                        std::to_string(weighted) + " markers explained in a window's first frame";
        }
        continue;
      }
    }
    const PointsData window = PointsWindow(points, begin, begin + length);
    LabelsData part;
    LabelSummary summary;
    try {
      summary = LabelPoints(model, window, trial.up, label, &part);
    } catch (const InputError& e) {
      if (first_error.empty()) first_error = e.problem();
      continue;
    }
    ++started;
    labeled_windows->emplace_back(static_cast<int>(begin), static_cast<int>(begin + length));
    for (int64_t t = 0; t < length; ++t) {
      for (int m = 0; m < M; ++m) {
        const int64_t from = t * M + m, to = (begin + t) * M + m;
        labels->point_index[to] = part.point_index[from];
        labels->confidence[to] = part.confidence[from];
        labels->flags[to] = part.flags[from];
        for (int k = 0; k < 3; ++k) labels->position[3 * to + k] = part.position[3 * from + k];
      }
    }
    total.frames = T;
    total.markers = summary.markers;
    total.dof = summary.dof;
    total.points += summary.points;
    total.labeled_marker_frames += summary.labeled_marker_frames;
    total.tracked_frames += summary.tracked_frames;
    total.starts += summary.starts;
    total.start_attempts += summary.start_attempts;
    total.losses += summary.losses;
    total.seconds += summary.seconds;
    total.start_seconds += summary.start_seconds;
  }
  total.seconds += screen_seconds;
  total.start_seconds += screen_seconds;
  if (started == 0) {
    throw InputError(trial.path, "/points", "no window of the trial starts: " + first_error,
                     "check that the points show one subject carrying the marker set's markers (in "
                     "metres)");
  }
  return total;
}

// The median IK residual, with `model`, of each labeled window of the points
// trials (trials[first + i] is points trial i), in the order of `windows`.
std::vector<double> WindowResiduals(const Model& model, const std::vector<TrialMarkers>& trials,
                                    const std::vector<std::vector<std::pair<int, int>>>& windows,
                                    int first, const SubjectFromPointsOptions& options, int round) {
  const std::vector<FrameCandidate> fits =
      SolveFramePoses(model, trials, FramePoseOptions{options.calibration.min_marker_fraction, ""},
                      options.threads);
  std::vector<double> window_rms;
  for (size_t i = 0; i < windows.size(); ++i) {
    for (size_t w = 0; w < windows[i].size(); ++w) {
      std::vector<double> frame_rms;
      for (const FrameCandidate& c : fits) {
        if (c.trial == first + static_cast<int>(i) && c.frame >= windows[i][w].first &&
            c.frame < windows[i][w].second)
          frame_rms.push_back(c.rms_residual_m);
      }
      // A window no frame of which IK solves fits worst.
      window_rms.push_back(frame_rms.empty() ? std::numeric_limits<double>::infinity()
                                             : Median(frame_rms, 0.0));
      MC_LOG(kDebug) << "round " << round << ", window at frame " << windows[i][w].first << ": RMS "
                     << Mm(window_rms.back()) << " mm";
    }
  }
  return window_rms;
}

// `trials` with the windows not kept (keep: in the order of `windows`) unseen.
std::vector<TrialMarkers> WithoutWindows(
    std::vector<TrialMarkers> trials, const std::vector<std::vector<std::pair<int, int>>>& windows,
    int first, const std::vector<char>& keep) {
  size_t k = 0;
  for (size_t i = 0; i < windows.size(); ++i) {
    TrialMarkers& trial = trials[first + i];
    for (const auto& [begin, end] : windows[i]) {
      if (!keep[k++]) {
        trial.positions
            .middleRows(static_cast<int64_t>(begin) * trial.num_markers,
                        static_cast<int64_t>(end - begin) * trial.num_markers)
            .setConstant(NAN);
      }
    }
  }
  return trials;
}

// Swaps markers a and b of a labeling in every frame.
void ExchangeLabels(LabelsData* labels, int num_markers, int a, int b) {
  for (int64_t t = 0; t < labels->num_frames; ++t) {
    const int64_t i = t * num_markers + a, j = t * num_markers + b;
    std::swap(labels->point_index[i], labels->point_index[j]);
    std::swap(labels->confidence[i], labels->confidence[j]);
    std::swap(labels->flags[i], labels->flags[j]);
    for (int k = 0; k < 3; ++k) std::swap(labels->position[3 * i + k], labels->position[3 * j + k]);
  }
}

// One run of the alternation (steps 2-4) from the scaled template with the
// loose schedule of `options`: into *model, *previous (the last labels) and
// *summary's rounds, last labeling, calibration and converged.
void Alternate(const SubjectTemplate& subject_template, const SubjectTemplate& scaled,
               const std::vector<TrialMarkers>& labeled_trials,
               const std::vector<PointsTrial>& points_trials,
               const SubjectFromPointsOptions& options, Model* model_out,
               std::vector<LabelsData>* previous_out, SubjectFromPointsSummary* summary_out) {
  const Model& raw = subject_template.model;
  Model model = scaled.model;
  std::vector<LabelsData> previous;
  SubjectFromPointsSummary& summary = *summary_out;
  const int loose = LooseRounds(options);
  const MirrorMap mirror = MakeMirrorMap(raw);
  summary.mirror_pairs = mirror.num_pairs;
  MirrorHistory mirror_history;  // the mirror check's decisions, all rounds
  for (int round = 0;; ++round) {
    const auto round_begin = std::chrono::steady_clock::now();
    const LabelOptions label = RoundLabelOptions(options, round);
    CalibrationRound info;
    info.round = round;
    info.accept_gate_m = label.start.accept_gate_m;
    info.gate_m = label.tracker.gate_m;
    info.outlier_m = label.tracker.outlier_min_m;
    std::vector<LabelsData> labels(points_trials.size());
    std::vector<std::vector<std::pair<int, int>>> windows(points_trials.size());
    summary.last_labeling.clear();
    for (size_t i = 0; i < points_trials.size(); ++i) {
      LabelOptions trial_label = label;
      trial_label.input_path = points_trials[i].path;
      const auto label_trial = [&] {
        return round < loose && options.start_windows > 0
                   ? LabelWindows(model, points_trials[i], trial_label, options.start_windows,
                                  options.start_window_frames, &labels[i], &windows[i])
                   : LabelPoints(model, *points_trials[i].points, points_trials[i].up, trial_label,
                                 &labels[i]);
      };
      try {
        try {
          summary.last_labeling.push_back(label_trial());
        } catch (const InputError&) {
          // No frame explains loose_min_fraction of the markers: the
          // labeler's own fraction.
          if (trial_label.start.min_fraction <= options.label.start.min_fraction) throw;
          trial_label.start.min_fraction = options.label.start.min_fraction;
          summary.last_labeling.push_back(label_trial());
        }
      } catch (const InputError& e) {
        throw InputError(
            e.file(), e.place(),
            "no subject fits (round " + std::to_string(round) + " of labeling with " +
                (round == 0 ? "the scaled template" : "the subject calibrated so far") +
                "): " + e.problem(),
            "check that the points show one subject carrying the marker set's markers "
            "(in metres), and that the template's links and rough offsets match it");
      }
      info.labeled += CountLabeled(labels[i]);
      info.label_seconds += summary.last_labeling.back().seconds;
      info.start_seconds += summary.last_labeling.back().start_seconds;
    }
    if (!previous.empty()) {
      info.changed = 0;
      for (size_t i = 0; i < labels.size(); ++i)
        info.changed += CountChanged(previous[i], labels[i]);
      if (info.changed > 0) LogChangedMarkers(raw, previous, labels, round);
    }
    // Converged only once a calibration at the template's own priors made
    // the model that labeled this round.
    const bool strict = round > loose;
    const bool converged =
        strict && info.changed >= 0 &&
        info.changed <= options.converged_fraction * std::max<int64_t>(1, info.labeled);
    if (converged || round + 1 >= options.max_rounds) {
      summary.converged = converged;
      info.seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - round_begin).count();
      summary.rounds.push_back(info);
      MC_LOG(kDebug) << "round " << round << ": " << info.labeled << " labeled, " << info.changed
                     << " changed; " << (converged ? "converged" : "stopped at --max-rounds");
      previous = std::move(labels);
      break;
    }
    std::vector<TrialMarkers> trials = labeled_trials;
    for (size_t i = 0; i < labels.size(); ++i) {
      trials.push_back(ConfidentMarkers(labels[i], raw.num_markers(), points_trials[i].path,
                                        options.min_confidence, &info.calibrated_on));
    }
    // While the labels are loose, a short fit: run to convergence on them,
    // a wrong label's marker is moved to where it fits (PiG walk seed 2: 100
    // iterations on round 0's labels gave a model that labels 88.8 %, 20 one
    // that labels 99.9 %).
    SubjectCalibrationOptions calibration = options.calibration;
    if (round < loose) {
      calibration.bundle.max_iterations =
          std::min(calibration.bundle.max_iterations, options.loose_max_iterations);
      calibration.max_frames = std::min(calibration.max_frames, options.loose_max_frames);
    }
    // The loose rounds' priors sit at the scaled template (nearer the
    // subject: wrong labels pull less far); the later ones at the template
    // itself, as a calibration from labels (whose priors the data leave some
    // offsets to: PiG walk, 32 mm RMS between the two for the same labels).
    const auto calibration_begin = std::chrono::steady_clock::now();
    const bool windowed = round < loose && options.start_windows > 0;
    // With windows, a loose round's windows are ranked for the core by
    // their residuals with a model of the subject: in the first round a
    // short calibration on all of them (the scaled template is too rough
    // to tell a window that started wrong), in the later ones the model
    // the round labeled with (calibrated on the round before's core and
    // kept windows), which saves that fit.
    const bool rank_by_fit = windowed && (round == 0 || !options.rank_windows_by_last_model);
    SubjectCalibrationOptions first_calibration = calibration;
    if (rank_by_fit) {
      first_calibration.bundle.max_iterations =
          std::min(calibration.bundle.max_iterations, options.window_rank_max_iterations);
    }
    SubjectCalibrationResult calibrated;
    if (!windowed || rank_by_fit) {
      calibrated =
          CalibrateSubject(round < loose ? scaled : subject_template, trials, first_calibration);
      ++info.fits;
    }
    if (windowed) {
      // Windows that started wrong (CMU 85_02: the body turned 180 degrees,
      // left for right and front for back, explains as many markers within
      // round 0's gate) disagree with a calibration on all of them. They may
      // be nearly half (7 of 16), so the median window is no reference:
      // first the better-fitting half, calibrated alone, is the core; then
      // every window is judged against that calibration, and only those over
      // window_keep_ratio x the core's median residual (and over the marker
      // sigma) are dropped.
      const int first = static_cast<int>(labeled_trials.size());
      const std::vector<double> all_rms = WindowResiduals(rank_by_fit ? calibrated.model : model,
                                                          trials, windows, first, options, round);
      const double half_below = Median(all_rms, 0.0);
      std::vector<char> keep(all_rms.size());
      for (size_t k = 0; k < all_rms.size(); ++k) keep[k] = all_rms[k] <= half_below;
      const int core = static_cast<int>(std::count(keep.begin(), keep.end(), 1));
      info.windows = static_cast<int>(all_rms.size());
      info.windows_kept = info.windows;
      if (core > 0 && core < info.windows) {
        const std::vector<TrialMarkers> core_trials = WithoutWindows(trials, windows, first, keep);
        calibrated = CalibrateSubject(scaled, core_trials, calibration);
        ++info.fits;
        const std::vector<double> rms =
            WindowResiduals(calibrated.model, trials, windows, first, options, round);
        std::vector<double> core_rms;
        for (size_t k = 0; k < rms.size(); ++k)
          if (keep[k]) core_rms.push_back(rms[k]);
        // A window within the expected marker residual is no outlier (on
        // synthetic data the core's median is under a millimetre).
        const double keep_below = std::max(options.window_keep_ratio * Median(core_rms, 0.0),
                                           options.calibration.bundle.marker_sigma_m);
        std::vector<char> kept(rms.size());
        for (size_t k = 0; k < rms.size(); ++k) kept[k] = rms[k] <= keep_below;
        info.windows_kept = static_cast<int>(std::count(kept.begin(), kept.end(), 1));
        MC_LOG(kDebug) << "round " << round << ": " << info.windows_kept << " of " << info.windows
                       << " windows kept (RMS <= " << Mm(keep_below) << " mm, " << core
                       << " in the core)";
        // The core's calibration stands when exactly the core is kept.
        if (kept != keep) {
          calibrated =
              CalibrateSubject(scaled, WithoutWindows(trials, windows, first, kept), calibration);
          ++info.fits;
        }
      } else if (!rank_by_fit) {  // no core to tell apart: all windows, a full fit
        calibrated = CalibrateSubject(scaled, trials, calibration);
        ++info.fits;
      }
    }
    if (round >= loose && options.mirror_check && mirror.num_pairs > 0) {
      // The labels just calibrated on, exchanged where the twins say so;
      // the next round labels with the model recalibrated on them.
      const int first = static_cast<int>(labeled_trials.size());
      MirrorCheckResult check =
          CheckMirrorExchanges(subject_template, mirror, &trials, first, std::move(calibrated),
                               calibration, options.mirror, round, &mirror_history);
      info.fits += check.fits;
      for (const MirrorExchange& e : check.tried) summary.mirror_exchanges.push_back(e);
      for (const MirrorSkip& s : check.skipped) summary.mirror_skipped.push_back(s);
      for (const auto& [a, b] : check.exchanged) {
        for (LabelsData& l : labels) ExchangeLabels(&l, raw.num_markers(), a, b);
      }
      calibrated = std::move(check.calibrated);
    }
    info.calibration_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - calibration_begin).count();
    info.calibration_rms_m = calibrated.summary.all_frames_rms_m;
    info.frames_fitted = calibrated.summary.frames_used;
    model = std::move(calibrated.model);
    summary.calibration = std::move(calibrated.summary);
    info.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - round_begin).count();
    MC_LOG(kDebug) << "round " << round << ": " << info.labeled << " labeled, " << info.changed
                   << " changed, calibrated on " << info.calibrated_on << " labels, RMS "
                   << Mm(info.calibration_rms_m) << " mm";
    summary.rounds.push_back(info);
    previous = std::move(labels);
  }

  *model_out = std::move(model);
  *previous_out = std::move(previous);
}

}  // namespace

void SubjectFromPointsOptions::Validate() const {
  calibration.Validate();
  if (max_rounds < 2) throw UsageError("--max-rounds must be at least 2 (label, calibrate, label)");
  if (!(converged_fraction >= 0 && converged_fraction < 1)) {
    throw UsageError("converged_fraction must be in [0, 1)");
  }
  if (!(min_confidence >= 0 && min_confidence < 1)) {
    throw UsageError("min_confidence must be in [0, 1)");
  }
  for (const std::vector<double>* schedule :
       {&loose_accept_gate_m, &loose_gate_m, &loose_outlier_m}) {
    for (double v : *schedule) {
      if (!(std::isfinite(v) && v > 0)) throw UsageError("the loose schedules' gates must be > 0");
    }
  }
  if (threads < 1) throw UsageError("--threads must be at least 1");
  if (!(loose_min_fraction > 0 && loose_min_fraction <= 1)) {
    throw UsageError("loose_min_fraction must be in (0, 1]");
  }
  if (start_windows < 0 || start_window_frames < 1) {
    throw UsageError("start_windows must be >= 0 and start_window_frames >= 1");
  }
  Require(std::isfinite(window_keep_ratio) && window_keep_ratio >= 1, "SubjectFromPointsOptions",
          "window_keep_ratio",
          "must be >= 1 (a window is dropped when it fits over this times worse than the core)");
  mirror.Validate();
  links_only.Validate();
  Require(window_rank_max_iterations >= 1, "SubjectFromPointsOptions", "window_rank_max_iterations",
          "must be >= 1");
  if (loose_max_iterations < 1 || loose_max_frames < 1) {
    throw UsageError("loose_max_iterations and loose_max_frames must be at least 1");
  }
  // Each throws OptionsError, a UsageError naming the options and field.
  label.tracker.Validate();
  label.start.Validate();
  label.rewind_options.Validate();
}

double RobustUpExtent(const Eigen::Vector3d* points, int num_points, const Eigen::Vector3d& up) {
  if (num_points < 4) return 0;
  // The horizontal median (per axis of the plane), then heights of the
  // points near it.
  Eigen::Vector3d a = up.unitOrthogonal(), b = up.cross(a);
  std::vector<double> pa(num_points), pb(num_points);
  for (int i = 0; i < num_points; ++i) pa[i] = a.dot(points[i]), pb[i] = b.dot(points[i]);
  const double ma = Median(pa, 0.0), mb = Median(pb, 0.0);
  std::vector<double> heights;
  for (int i = 0; i < num_points; ++i) {
    if (std::hypot(pa[i] - ma, pb[i] - mb) <= 1.2) heights.push_back(up.dot(points[i]));
  }
  if (heights.size() < 4) return 0;
  std::sort(heights.begin(), heights.end());
  return heights[heights.size() - 2] - heights[1];
}

double CloudHeight(const PointsData& points, const Eigen::Vector3d& up, int min_points) {
  std::vector<double> extents;
  for (int64_t t = 0; t < points.num_frames(); ++t) {
    const IndexRange r = points.Points(t);
    if (r.size() < std::max(4, min_points)) continue;
    extents.push_back(
        RobustUpExtent(points.position.data() + r.begin, static_cast<int>(r.size()), up));
  }
  return Median(extents, 0.0);
}

double TemplateHeight(const Model& model) {
  KinematicsData data(model);
  ForwardKinematics(model, model.DefaultPose(), &data);
  std::vector<Eigen::Vector3d> markers;
  for (int m = 0; m < model.num_markers(); ++m) {
    if (model.marker(m).weight > 0) markers.push_back(data.marker_in_world[m]);
  }
  return RobustUpExtent(markers.data(), static_cast<int>(markers.size()), Eigen::Vector3d::UnitZ());
}

Model ScaledModel(const Model& model, double s) {
  Model out = model;
  for (int l = 1; l < model.num_links(); ++l) {
    Link& link = out.mutable_link(l);
    link.parent_from_joint.translation *= s;
  }
  for (int l = 0; l < model.num_links(); ++l) {
    Capsule& capsule = out.mutable_link(l).capsule;
    capsule.start *= s, capsule.end *= s, capsule.radius *= s;
  }
  for (int m = 0; m < model.num_markers(); ++m) out.mutable_marker(m).marker_in_link *= s;
  return out;
}

SubjectFromPointsResult CalibrateSubjectFromPoints(const SubjectTemplate& subject_template,
                                                   const std::vector<TrialMarkers>& labeled_trials,
                                                   const std::vector<PointsTrial>& points_trials,
                                                   const SubjectFromPointsOptions& options) {
  options.Validate();
  if (points_trials.empty()) throw UsageError("give at least one --points trial");
  // Links-only markers: the start needs enough markers with offsets; those
  // a labeled trial labels count (its labels place them).
  const std::vector<char> labeled_links_only =
      LinksOnlyLabeledIn(subject_template, labeled_trials, options.found_fraction);
  CheckLinksOnlyStart(subject_template, labeled_links_only);
  const auto begin_time = std::chrono::steady_clock::now();
  SubjectFromPointsSummary summary;
  const Model& raw = subject_template.model;

  // Links-only markers are left out of the start search, the labeling and
  // the calibration until they are found (below).
  // Those the labeled trials label stay in, without an offset: every
  // calibration places them from their labels (the --trial path's way).
  const LinksOnlyMarkers links_only = FindLinksOnlyMarkers(subject_template, labeled_links_only);
  const SubjectTemplate known = links_only.markers.empty()
                                    ? subject_template
                                    : WithoutLinksOnlyMarkers(subject_template, labeled_links_only);
  for (int m = 0; m < raw.num_markers(); ++m)
    if (!labeled_links_only.empty() && labeled_links_only[m])
      summary.links_only_labeled.push_back(raw.marker(m).name);
  const Model& known_model = known.model;
  int weighted = 0;
  for (const Marker& marker : known_model.markers()) weighted += marker.weight > 0;

  // 1. Scale first. Where labeled trials place links-only markers, the start
  // is instead their calibration: the scaled template has no offset to label
  // those markers by, the labeled trials' model has (and is the subject's
  // size already: scale 1, the labeler's own gates from the first labeling).
  SubjectTemplate scaled = known;
  SubjectFromPointsOptions alternation = options;
  if (!summary.links_only_labeled.empty()) {
    const SubjectCalibrationResult labeled =
        CalibrateSubject(known, labeled_trials, options.calibration);
    scaled.model = labeled.model;
    summary.labeled_start_rms_m = labeled.summary.all_frames_rms_m;
    alternation.loose_accept_gate_m.clear();
    alternation.loose_gate_m.clear();
    alternation.loose_outlier_m.clear();
  }
  summary.template_height_m = TemplateHeight(scaled.model);
  {
    std::vector<double> heights;
    for (const PointsTrial& trial : points_trials) {
      const double h =
          CloudHeight(*trial.points, trial.up, static_cast<int>(std::ceil(0.5 * weighted)));
      const double ratio = summary.template_height_m > 0 ? h / summary.template_height_m : 0;
      if (!(ratio > 0.5 && ratio < 2.0)) {
        char problem[400];
        std::snprintf(
            problem, sizeof(problem),
            "the points stand %.3g units tall (median over the frames with at least "
            "half of the %d markers' count of points), the template's markers %.3g m: "
            "%s",
            h, weighted, summary.template_height_m,
            h == 0 ? "no frame has enough points" : "not a subject of this template in metres");
        throw InputError(trial.path, "/points", problem,
                         "check that the points are in metres (mc-import converts C3D and TRC "
                         "units) and belong to a subject the template can be scaled to (0.5-2x)");
      }
      heights.push_back(h);
    }
    summary.cloud_height_m = Median(heights, 0.0);
    summary.scale = options.scale_first && summary.links_only_labeled.empty()
                        ? summary.cloud_height_m / summary.template_height_m
                        : 1.0;
    scaled.model = ScaledModel(scaled.model, summary.scale);
  }

  // 2-4. Label, calibrate, label again.
  SubjectFromPointsResult result;
  Model model;
  std::vector<LabelsData> previous;
  Alternate(known, scaled, labeled_trials, points_trials, alternation, &model, &previous, &summary);

  // The links-only markers among the points no marker holds; those found
  // join the markers, and the alternation goes on with them (strict gates:
  // the others are calibrated).
  std::vector<char> links_only_marker(raw.num_markers(), 0);
  for (int m : links_only.markers) links_only_marker[m] = 1;
  // A strict alternation (the labeler's own gates: the others are
  // calibrated) from `start`, its rounds numbered on.
  const auto alternate_on = [&](const SubjectTemplate& priors, Model start) {
    SubjectFromPointsOptions strict = options;
    strict.loose_accept_gate_m.clear();
    strict.loose_gate_m.clear();
    strict.loose_outlier_m.clear();
    SubjectTemplate start_template = priors;
    start_template.model = std::move(start);
    const size_t before = summary.rounds.size();
    Alternate(priors, start_template, labeled_trials, points_trials, strict, &model, &previous,
              &summary);
    for (size_t r = before; r < summary.rounds.size(); ++r)
      summary.rounds[r].round += static_cast<int>(before);
    return static_cast<int>(summary.rounds.size() - before);
  };
  if (!links_only.markers.empty()) {
    std::vector<const PointsData*> points;
    std::vector<TrialMarkers> confident;
    for (size_t i = 0; i < points_trials.size(); ++i) {
      int64_t count = 0;
      points.push_back(points_trials[i].points);
      confident.push_back(ConfidentMarkers(previous[i], raw.num_markers(), points_trials[i].path,
                                           options.min_confidence, &count));
    }
    summary.links_only = FindLinksOnlyMarkerPoints(model, links_only, points, previous, confident,
                                                   options.calibration.min_marker_fraction,
                                                   options.links_only, options.threads);
    SubjectTemplate with_found = known;
    Model start = model;
    // The placeholders join like the found ones (labeled and calibrated, so
    // that they hold their clusters' points), and leave again after.
    int found = 0;
    std::vector<int> placeholders;
    for (size_t k = 0; k < links_only.markers.size(); ++k) {
      const LinksOnlyMarkerResult& r = summary.links_only[k];
      if (!r.found && !r.placeholder) continue;
      const int m = links_only.markers[k];
      for (Model* target : {&with_found.model, &start}) {
        target->mutable_marker(m).weight = raw.marker(m).weight;
        target->mutable_marker(m).marker_in_link = r.offset;
      }
      if (r.found)
        ++found;
      else
        placeholders.push_back(m);
    }
    MC_LOG(kDebug) << found << " of " << links_only.markers.size() << " links-only markers found, "
                   << placeholders.size() << " placeholders";
    if (found + placeholders.size() > 0)
      summary.links_only_rounds = alternate_on(with_found, std::move(start));
    // Out again: the model, the last calibration's markers and the labels
    // as for an undetermined marker (weight 0, no offset, no labels).
    for (int m : placeholders) {
      model.mutable_marker(m).weight = 0;
      model.mutable_marker(m).marker_in_link = known_model.marker(m).marker_in_link;
      MarkerResult& marker = summary.calibration.markers[m];
      marker.offset = marker.template_offset = known_model.marker(m).marker_in_link;
      marker.calibration_frames = marker.all_frames = 0;
      marker.calibration_rms_m = marker.calibration_max_m = NAN;
      marker.all_rms_m = marker.all_max_m = NAN;
      const std::string entry = "offset of " + marker.name;
      std::vector<std::string>& undetermined = summary.calibration.undetermined;
      if (std::find(undetermined.begin(), undetermined.end(), entry) == undetermined.end())
        undetermined.push_back(entry);
      marker.determined = false;
    }
    for (size_t i = 0; i < points_trials.size(); ++i)
      RemoveMarkerLabels(*points_trials[i].points, placeholders, &previous[i]);
  }

  // Markers the labeler (almost) never found: their offsets stay the template's.
  for (int m = 0; m < raw.num_markers(); ++m) {
    if (raw.marker(m).weight <= 0 || links_only_marker[m]) continue;
    bool found = false;
    for (const LabelsData& labels : previous) {
      int64_t count = 0;
      for (int t = 0; t < labels.num_frames; ++t)
        count += labels.point_index[t * raw.num_markers() + m] >= 0;
      found = found || count >= options.found_fraction * labels.num_frames;
    }
    if (!found) summary.markers_not_found.push_back(raw.marker(m).name);
  }
  model.name = raw.name;
  result.model = std::move(model);
  result.labels = std::move(previous);
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin_time).count();
  result.summary = std::move(summary);
  return result;
}

std::string SubjectFromPointsSummary::Report() const {
  std::ostringstream out;
  char line[400];
  std::snprintf(line, sizeof(line),
                "from unlabeled points: template height %.3f m, points %.3f m: scaled by %.3f "
                "first\n",
                template_height_m, cloud_height_m, scale);
  out << line;
  if (!links_only_labeled.empty()) {
    out << "  started from the labeled trials' calibration (all frames RMS "
        << Mm(labeled_start_rms_m) << " mm), not the scaled template: they label "
        << links_only_labeled.size() << " links-only marker"
        << (links_only_labeled.size() == 1 ? "" : "s") << ", which their labels place:";
    for (const std::string& name : links_only_labeled) out << " " << name;
    out << "\n";
  }
  for (const CalibrationRound& r : rounds) {
    std::snprintf(
        line, sizeof(line),
        "  round %d (gates: start %s, track %s, outlier %s mm): %lld marker-frames "
        "labeled%s, %s changed%s%s; %.1f s (labeling %.1f, of which starts %.1f; "
        "calibration %.1f, %d fits)\n",
        r.round, Mm(r.accept_gate_m).c_str(), Mm(r.gate_m).c_str(), Mm(r.outlier_m).c_str(),
        static_cast<long long>(r.labeled),
        r.windows > 0 ? (" in " + std::to_string(r.windows) + " windows (" +
                         std::to_string(r.windows_kept) + " kept)")
                            .c_str()
                      : "",
        r.changed < 0 ? "-" : std::to_string(r.changed).c_str(),
        std::isfinite(r.calibration_rms_m) ? ", calibrated: RMS " : "",
        std::isfinite(r.calibration_rms_m) ? (Mm(r.calibration_rms_m) + " mm").c_str() : "",
        r.seconds, r.label_seconds, r.start_seconds, r.calibration_seconds, r.fits);
    out << line;
  }
  out << "  "
      << (converged ? "converged: the labels stopped changing"
                    : "NOT converged within the rounds allowed (--max-rounds)")
      << " after " << rounds.size() << " labelings\n";
  if (!markers_not_found.empty()) {
    out << "  markers never found (offsets held at the template's):";
    for (const std::string& name : markers_not_found) out << " " << name;
    out << "\n";
  }
  if (!links_only.empty()) {
    const int found =
        static_cast<int>(std::count_if(links_only.begin(), links_only.end(),
                                       [](const LinksOnlyMarkerResult& r) { return r.found; }));
    std::snprintf(line, sizeof(line),
                  "  links-only markers (no offset in the marker set; left out of the start and "
                  "the first %zu labelings): %d of %zu found among the points no marker holds "
                  "(%d labelings with them), %zu undetermined (written with weight 0)\n",
                  rounds.size() - links_only_rounds, found, links_only.size(), links_only_rounds,
                  links_only.size() - found);
    out << line;
    for (const LinksOnlyMarkerResult& r : links_only) {
      if (r.found) {
        std::snprintf(line, sizeof(line),
                      "    %s (%s): found at [%s %s %s] mm in its link, a point in %.0f %% of the "
                      "frames searched, spread %s mm\n",
                      r.name.c_str(), r.link.c_str(), Mm(r.offset.x()).c_str(),
                      Mm(r.offset.y()).c_str(), Mm(r.offset.z()).c_str(), 100 * r.frame_fraction,
                      Mm(r.spread_m).c_str());
      } else {
        std::snprintf(
            line, sizeof(line), "    %s (%s): undetermined: %s%s\n", r.name.c_str(), r.link.c_str(),
            r.reason.c_str(),
            r.placeholder ? "; held a cluster as a placeholder (labels not written)" : "");
      }
      out << line;
    }
  }
  if (mirror_pairs > 0) {
    int accepted = 0;
    for (const MirrorExchange& e : mirror_exchanges) accepted += e.accepted;
    out << "  mirror check (" << mirror_pairs << " left/right marker pairs): " << accepted
        << " exchange" << (accepted == 1 ? "" : "s") << " of " << mirror_exchanges.size()
        << " tried";
    if (!mirror_skipped.empty())
      out << ", " << mirror_skipped.size() << " refused before not tried again";
    out << "\n";
    for (const MirrorExchange& e : mirror_exchanges) {
      std::snprintf(line, sizeof(line),
                    "    round %d: %s <-> %s %s: distances to their neighbours misfit their twins' "
                    "by %.1f spreads, exchanged %.1f; offsets off their twins' mirrored ones by "
                    "%s mm, exchanged %s; RMS %s -> %s mm%s\n",
                    e.round, e.marker_a.c_str(), e.marker_b.c_str(),
                    e.accepted ? "EXCHANGED" : "kept", e.distances_before, e.distances_after,
                    Mm(e.offsets_before_m).c_str(), Mm(e.offsets_after_m).c_str(),
                    Mm(e.residual_before_m).c_str(), Mm(e.residual_after_m).c_str(),
                    e.screened ? " (the screen's cheap fits: not recalibrated)" : "");
      out << line;
    }
    for (const MirrorSkip& s : mirror_skipped) {
      std::snprintf(line, sizeof(line),
                    "    round %d: %s <-> %s kept, not recalibrated: refused in round %d on the "
                    "same evidence (distances misfit by %.1f spreads, exchanged %.1f; %.2f %% of "
                    "its labels changed since)\n",
                    s.round, s.marker_a.c_str(), s.marker_b.c_str(), s.refused_round,
                    s.distances_before, s.distances_after, 100 * s.labels_changed);
      out << line;
    }
  }
  out << calibration.Report();
  return out.str();
}

std::string SubjectFromPointsSummary::Json() const {
  std::vector<std::string> round_json;
  for (const CalibrationRound& r : rounds) {
    JsonObject round;
    round.Add("round", r.round).Add("accept_gate_m", r.accept_gate_m).Add("gate_m", r.gate_m);
    round.Add("outlier_m", r.outlier_m).Add("labeled", r.labeled);
    round.AddJson("changed", r.changed < 0 ? "null" : std::to_string(r.changed));
    round.Add("calibrated_on", r.calibrated_on).Add("windows", r.windows);
    round.Add("windows_kept", r.windows_kept).Add("calibration_rms_m", r.calibration_rms_m);
    round.Add("seconds", r.seconds).Add("label_seconds", r.label_seconds);
    round.Add("start_seconds", r.start_seconds).Add("calibration_seconds", r.calibration_seconds);
    round.Add("fits", r.fits).Add("frames_fitted", r.frames_fitted);
    round_json.push_back(round.str());
  }
  JsonObject from_points;
  from_points.Add("template_height_m", template_height_m).Add("cloud_height_m", cloud_height_m);
  from_points.Add("scale", scale).AddBool("converged", converged).Add("seconds", seconds);
  from_points.AddJson("markers_not_found", JsonStringArray(markers_not_found));
  std::vector<std::string> links_only_json;
  for (const LinksOnlyMarkerResult& r : links_only) {
    JsonObject marker;
    marker.Add("name", r.name).Add("link", r.link).AddBool("found", r.found);
    marker.AddBool("placeholder", r.placeholder);
    marker.AddJson("offset_m", r.found || r.placeholder ? JsonArray({JsonNumberExact(r.offset.x()),
                                                                     JsonNumberExact(r.offset.y()),
                                                                     JsonNumberExact(r.offset.z())})
                                                        : "null");
    marker.Add("frame_fraction", r.frame_fraction).Add("spread_m", r.spread_m);
    marker.Add("reason", r.reason);
    links_only_json.push_back(marker.str());
  }
  from_points.AddJson("links_only", JsonArray(links_only_json));
  from_points.Add("links_only_rounds", links_only_rounds);
  from_points.AddJson("links_only_labeled", JsonStringArray(links_only_labeled));
  from_points.Add("labeled_start_rms_m", labeled_start_rms_m);
  from_points.AddJson("rounds", JsonArray(round_json));
  std::vector<std::string> exchange_json;
  for (const MirrorExchange& e : mirror_exchanges) {
    JsonObject exchange;
    exchange.Add("round", e.round);
    exchange.AddJson("markers", JsonStringArray({e.marker_a, e.marker_b}));
    exchange.Add("distances_before", e.distances_before);
    exchange.Add("distances_after", e.distances_after);
    exchange.Add("offsets_before_m", e.offsets_before_m);
    exchange.Add("offsets_after_m", e.offsets_after_m);
    exchange.Add("residual_before_m", e.residual_before_m);
    exchange.Add("residual_after_m", e.residual_after_m).AddBool("screened", e.screened);
    exchange.Add("screen_before_m", e.screen_before_m).Add("screen_after_m", e.screen_after_m);
    exchange.AddBool("accepted", e.accepted);
    exchange_json.push_back(exchange.str());
  }
  std::vector<std::string> skipped_json;
  for (const MirrorSkip& s : mirror_skipped) {
    JsonObject skipped;
    skipped.Add("round", s.round).AddJson("markers", JsonStringArray({s.marker_a, s.marker_b}));
    skipped.Add("refused_round", s.refused_round).Add("distances_before", s.distances_before);
    skipped.Add("distances_after", s.distances_after).Add("labels_changed", s.labels_changed);
    skipped_json.push_back(skipped.str());
  }
  JsonObject mirror;
  mirror.Add("pairs", mirror_pairs).AddJson("exchanges", JsonArray(exchange_json));
  mirror.AddJson("skipped", JsonArray(skipped_json));
  from_points.AddJson("mirror_check", mirror.str());
  return calibration.AsJsonObject().AddJson("from_points", from_points.str()).str() + "\n";
}

}  // namespace mc
