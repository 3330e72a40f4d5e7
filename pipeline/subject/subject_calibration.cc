#include "pipeline/subject/subject_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/statistics.h"
#include "pipeline/subject/subject_gauge.h"
#include "pipeline/subject/subject_segments.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void CheckPositive(double value, const char* option) {
  if (!(std::isfinite(value) && value > 0)) {
    throw UsageError(std::string(option) + " must be a finite number > 0");
  }
}

// Per-marker sums of squared residuals and maxima.
struct ResidualStats {
  explicit ResidualStats(int markers) : count(markers, 0), sum(markers, 0.0), max(markers, 0.0) {}
  void Add(int m, double distance) {
    ++count[m];
    sum[m] += distance * distance;
    max[m] = std::max(max[m], distance);
  }
  double Rms(int m) const { return count[m] > 0 ? std::sqrt(sum[m] / count[m]) : kNaN; }
  double TotalRms() const {
    double s = 0;
    int64_t n = 0;
    for (size_t m = 0; m < count.size(); ++m) {
      s += sum[m];
      n += count[m];
    }
    return n > 0 ? std::sqrt(s / n) : kNaN;
  }
  double TotalMax() const {
    double out = 0;
    for (size_t m = 0; m < count.size(); ++m) out = std::max(out, max[m]);
    return out;
  }
  std::vector<int64_t> count;
  std::vector<double> sum, max;
};

void AddResiduals(const Model& model, const Eigen::VectorXd& q,
                  const Eigen::Ref<const MarkerPositions>& targets, KinematicsData* data,
                  ResidualStats* stats) {
  ForwardKinematics(model, q, data);
  for (int m = 0; m < model.num_markers(); ++m) {
    if (model.marker(m).weight <= 0 || !targets.row(m).allFinite()) continue;
    stats->Add(m, (data->marker_in_world[m] - targets.row(m).transpose()).norm());
  }
}

// Places markers without a template offset: the median, over the frames, of
// the measured position in the link frame of the fitted pose.
void PlaceUnknownOffsets(const std::vector<char>& unknown, const std::vector<TrialMarkers>& trials,
                         const std::vector<FrameCandidate>& frames, Model* model) {
  KinematicsData data(*model);
  std::vector<std::vector<Eigen::Vector3d>> samples(model->num_markers());
  for (const FrameCandidate& frame : frames) {
    ForwardKinematics(*model, frame.q, &data);
    const auto targets = trials[frame.trial].Frame(frame.frame);
    for (int m = 0; m < model->num_markers(); ++m) {
      if (!unknown[m] || !targets.row(m).allFinite()) continue;
      const int link = model->marker(m).link;
      samples[m].push_back(data.world_from_link_rotation[link].transpose() *
                           (targets.row(m).transpose() - data.link_origin_in_world[link]));
    }
  }
  for (int m = 0; m < model->num_markers(); ++m) {
    std::vector<Eigen::Vector3d>& s = samples[m];
    if (s.empty()) continue;
    Eigen::Vector3d median;
    for (int k = 0; k < 3; ++k) {
      std::vector<double> v;
      for (const Eigen::Vector3d& p : s) v.push_back(p[k]);
      median[k] = MedianInPlace(std::span<double>(v));
    }
    model->mutable_marker(m).marker_in_link = median;
  }
}

}  // namespace

void SubjectCalibrationOptions::Validate() const {
  if (max_frames < 1) throw UsageError("--max-frames must be at least 1");
  if (!(min_marker_fraction > 0 && min_marker_fraction <= 1)) {
    throw UsageError("--min-marker-fraction must be in (0, 1]");
  }
  CheckPositive(max_residual_ratio, "--max-residual-ratio");
  CheckPositive(bundle.marker_sigma_m, "--marker-sigma-mm");
  CheckPositive(bundle.robust_scale, "--robust-scale");
  CheckPositive(bundle.scale_prior_sigma, "--length-prior");
  CheckPositive(bundle.pose_prior_sigma, "pose_prior_sigma");
  if (!(std::isfinite(bundle.limit_sigma) && bundle.limit_sigma >= 0)) {
    throw UsageError(
        "limit_sigma must be a finite number >= 0 (0: the poses not bound by the limits)");
  }
  CheckPositive(offset_prior_sigma_m, "--offset-prior-mm");
  CheckPositive(unknown_offset_prior_sigma_m, "unknown_offset_prior_sigma_m");
  CheckPositive(undetermined_ratio, "undetermined_ratio");
  CheckPositive(stray_excess_m, "stray_excess_m");
  if (!(free_stage_fraction >= 0 && free_stage_fraction < 1)) {
    throw UsageError("free_stage_fraction must be in [0, 1) (0: no free stage)");
  }
  if (free_stage_screen_iterations < 2)
    throw UsageError("free_stage_screen_iterations must be >= 2");
  widen_limits.Validate();
  if (bundle.max_iterations < 1) throw UsageError("--max-iterations must be at least 1");
}

SubjectCalibrationResult CalibrateSubject(const SubjectTemplate& subject_template,
                                          const std::vector<TrialMarkers>& given_trials,
                                          const SubjectCalibrationOptions& options) {
  options.Validate();
  const auto start_time = std::chrono::steady_clock::now();
  // CPU seconds per step in the debug log (where a calibration's time goes).
  std::clock_t phase_clock = std::clock();
  const auto phase = [&phase_clock](const char* step) {
    const std::clock_t now = std::clock();
    MC_LOG(kDebug) << "calibration step " << step << ": "
                   << static_cast<double>(now - phase_clock) / CLOCKS_PER_SEC << " s CPU";
    phase_clock = now;
  };
  const Model& base = subject_template.model;
  SubjectCalibrationSummary summary;
  // Points labeled wrong (far from their neighbours) are left out of every
  // step, the figures reported included; the report says how many.
  std::vector<TrialMarkers> trials = given_trials;
  for (TrialMarkers& trial : trials) {
    const std::vector<int64_t> dropped = DropStrayPositions(base, options.stray_excess_m, &trial);
    std::vector<std::pair<int64_t, int>> worst;
    int64_t total = 0;
    for (int m = 0; m < base.num_markers(); ++m) {
      total += dropped[m];
      if (dropped[m] > 0) worst.emplace_back(-dropped[m], m);
    }
    if (total == 0) continue;
    std::sort(worst.begin(), worst.end());
    std::string names;
    for (size_t k = 0; k < std::min<size_t>(worst.size(), 4); ++k) {
      names += (k ? ", " : "") + base.marker(worst[k].second).name + " " +
               std::to_string(-worst[k].first);
    }
    summary.warnings.push_back(trial.path + ": " + std::to_string(total) +
                               " marker positions left out as labeled wrong (" + names +
                               (worst.size() > 4 ? ", ..." : "") +
                               "): over twice their usual distance to most of their neighbours");
  }
  summary.template_name = base.name;
  summary.num_trials = static_cast<int>(trials.size());
  summary.symmetric = options.symmetric;
  summary.num_markers = base.num_markers();
  for (const TrialMarkers& trial : trials) summary.frames_total += trial.num_frames;

  FramePoseOptions pose_options;
  pose_options.min_marker_fraction = options.min_marker_fraction;
  pose_options.frame_ranges = options.frame_ranges;
  const int threads = std::max(1, options.bundle.threads);

  // 1. Template IK; markers without an offset are left out of the first pass
  // (when enough others remain) and then placed from it.
  std::vector<char> unknown(base.num_markers(), 0);
  int known_markers = 0;
  for (int m = 0; m < base.num_markers(); ++m) {
    unknown[m] = !subject_template.offset_known[m];
    known_markers += !unknown[m] && base.marker(m).weight > 0;
  }
  Model start = base;
  std::vector<FrameCandidate> candidates;
  if (std::find(unknown.begin(), unknown.end(), 1) != unknown.end() && known_markers >= 6) {
    Model known_only = base;
    for (int m = 0; m < base.num_markers(); ++m) {
      if (unknown[m]) known_only.mutable_marker(m).weight = 0;
    }
    FramePoseOptions first = pose_options;
    first.min_marker_fraction = std::min(
        1.0, options.min_marker_fraction * base.num_markers() / std::max(1, known_markers));
    candidates = SolveFramePoses(known_only, trials, first, threads);
    PlaceUnknownOffsets(unknown, trials, candidates, &start);
  }
  for (int round = 0; round < 2; ++round) {
    candidates = SolveFramePoses(start, trials, pose_options, threads);
    // A second round only for markers the data placed (from poses that saw them).
    if (std::find(unknown.begin(), unknown.end(), 1) == unknown.end() || candidates.empty()) break;
    PlaceUnknownOffsets(unknown, trials, candidates, &start);
  }
  summary.frames_candidates = static_cast<int>(candidates.size());
  phase("template IK");
  if (candidates.empty()) {
    int weighted = 0;
    for (const Marker& marker : base.markers()) weighted += marker.weight > 0;
    throw InputError(
        trials.empty() ? "(no trial)" : trials[0].path, "/labels/position",
        "no frame of the " + std::to_string(trials.size()) + " trial(s) has at least " +
            std::to_string(
                static_cast<int>(std::ceil(options.min_marker_fraction * weighted - 1e-9))) +
            " of the marker set's " + std::to_string(weighted) + " markers" +
            (options.frame_ranges.empty() ? "" : " within --frames " + options.frame_ranges),
        "check that the marker set matches the trials' marker names, or lower "
        "--min-marker-fraction");
  }

  // 2. Frames for coverage.
  std::vector<int> chosen;
  if (options.frame_ranges.empty()) {
    chosen = SelectCoverageFrames(base, candidates, options.max_frames, options.max_residual_ratio);
  } else {
    for (int i = 0; i < static_cast<int>(candidates.size()); ++i) chosen.push_back(i);
  }
  summary.frames_used = static_cast<int>(chosen.size());

  // 3. The joint estimate.
  const SegmentScales segments = MakeSegmentScales(base, options.symmetric);
  summary.num_scales = segments.num_scales();
  SubjectBundleProblem problem;
  problem.base = &base;
  problem.segments = &segments;
  SubjectBundleState state;
  state.scales.assign(segments.num_scales(), 1.0);
  for (int m = 0; m < base.num_markers(); ++m) {
    state.offsets.push_back(start.marker(m).marker_in_link);
    problem.offset_priors.push_back(start.marker(m).marker_in_link);
    problem.offset_prior_sigma_m.push_back(unknown[m] ? options.unknown_offset_prior_sigma_m
                                                      : options.offset_prior_sigma_m);
  }
  ResidualStats template_stats(base.num_markers());
  KinematicsData start_data(start);
  for (int i : chosen) {
    const FrameCandidate& c = candidates[i];
    const auto targets = trials[c.trial].Frame(c.frame);
    problem.targets.emplace_back(targets);
    problem.pose_priors.push_back(c.q);
    state.poses.push_back(c.q);
    AddResiduals(start, c.q, targets, &start_data, &template_stats);
  }
  summary.template_rms_m = template_stats.TotalRms();
  phase("frames");
  // The joint limits bound the fitted poses only when the data place some
  // markers (see limit_sigma): the template's offsets and their priors hold
  // each link frame in the template's convention, in which the limits are
  // meant; data-placed markers (prior 200 mm) let the fit choose a frame in
  // which the trial's poses lie past them.
  const SubjectBundleState start_state = state;
  SubjectBundleOptions bundle_options = options.bundle;
  if (std::find(unknown.begin(), unknown.end(), 1) == unknown.end()) bundle_options.limit_sigma = 0;
  // With the bound, the fit from the IK's start can crawl (nick_squat's
  // right arm: cost 40.7k -> 7.1k in 20 iterations, 5.2k in 100; all frames
  // 34 mm), as the data-placed offsets and the poses must turn together
  // along the limits; free, the same start falls to 3.9k in 20. So where
  // the bounded fit stops unconverged, a second fit runs from a stage without
  // the bound (free_stage_fraction of the iterations, the rest bounded), and
  // the one with the lower bounded cost is kept: the free stage can also
  // leave a links-only forearm turned past a limit that the bounded rest
  // does not undo (btk_sprint_start, kept always: fitted frames 8.7 -> 19
  // mm), where the fit from the start is the better one.
  summary.bundle = SolveSubjectBundle(problem, bundle_options, &state);
  if (bundle_options.limit_sigma > 0 && options.free_stage_fraction > 0 &&
      !summary.bundle.converged) {
    const int screen_iterations =
        std::min(bundle_options.max_iterations, options.free_stage_screen_iterations);
    SubjectBundleOptions free_options = bundle_options;
    free_options.limit_sigma = 0;
    free_options.max_iterations =
        std::max(1, static_cast<int>(std::lround(options.free_stage_fraction * screen_iterations)));
    SubjectBundleOptions rest_options = bundle_options;
    rest_options.max_iterations = std::max(1, screen_iterations - free_options.max_iterations);
    SubjectBundleState staged = start_state;
    summary.free_stage = SolveSubjectBundle(problem, free_options, &staged);
    summary.free_stage_rest = SolveSubjectBundle(problem, rest_options, &staged);
    summary.bounded_from_start = summary.bundle;
    // The screen ahead of where the first fit ended: the rest of the budget
    // goes on bounded from there. Behind, it stops (the bounded fit only
    // goes down, but the first fit had the whole budget to get where it is).
    const int used = free_options.max_iterations + rest_options.max_iterations;
    const bool ahead =
        summary.free_stage_rest.usable &&
        (!summary.bundle.usable || summary.free_stage_rest.final_cost < summary.bundle.final_cost);
    summary.free_stage_screened = used < bundle_options.max_iterations && !ahead;
    if (used < bundle_options.max_iterations && ahead && !summary.free_stage_rest.converged) {
      SubjectBundleOptions more_options = bundle_options;
      more_options.max_iterations = bundle_options.max_iterations - used;
      SubjectBundleState more = staged;
      const SubjectBundleSummary more_summary = SolveSubjectBundle(problem, more_options, &more);
      if (more_summary.usable) {
        summary.free_stage_rest.iterations += more_summary.iterations;
        summary.free_stage_rest.final_cost = more_summary.final_cost;
        summary.free_stage_rest.converged = more_summary.converged;
        summary.free_stage_rest.message = more_summary.message;
        staged = std::move(more);
      }
    }
    summary.free_stage_kept =
        summary.free_stage_rest.usable &&
        (!summary.bundle.usable || summary.free_stage_rest.final_cost < summary.bundle.final_cost);
    if (summary.free_stage_kept) {
      summary.bundle = summary.free_stage_rest;
      state = std::move(staged);
    }
  }
  phase("bundle");
  if (!summary.bundle.usable) {
    throw InputError(trials[0].path, "the joint fit",
                     "the solver found no usable solution: " + summary.bundle.message,
                     "check the marker set against the template (links, rough offsets)");
  }
  SubjectCalibrationResult result;
  result.model = CalibratedModel(base, segments, state);
  const Model& model = result.model;

  ResidualStats fit_stats(base.num_markers());
  KinematicsData data(model);
  for (size_t f = 0; f < problem.targets.size(); ++f) {
    AddResiduals(model, state.poses[f], problem.targets[f], &data, &fit_stats);
  }
  summary.calibration_rms_m = fit_stats.TotalRms();

  // 4. Every usable frame with the calibrated model.
  // Each fitted frame also starts from its pose in the joint fit.
  std::vector<FrameCandidate> fitted;
  for (size_t f = 0; f < chosen.size(); ++f) {
    fitted.push_back(candidates[chosen[f]]);
    fitted.back().q = state.poses[f];
  }
  std::vector<FrameCandidate> all = SolveFramePoses(model, trials, pose_options, threads, &fitted);
  if (bundle_options.limit_sigma > 0 && options.widen_limits.enabled) {
    summary.widened_limits = WidenPressedLimits(state.poses, trials, pose_options, threads,
                                                options.widen_limits, &result.model, &all);
    phase("joint limits");
  }
  ResidualStats all_stats(base.num_markers());
  for (const FrameCandidate& c : all) {
    AddResiduals(model, c.q, trials[c.trial].Frame(c.frame), &data, &all_stats);
  }
  summary.all_frames_rms_m = all_stats.TotalRms();
  summary.all_frames_max_m = all_stats.TotalMax();
  phase("all frames");

  // 5. What the data determined.
  const SubjectUncertainty uncertainty = EstimateSubjectUncertainty(problem, options.bundle, state);
  for (int l = 1; l < base.num_links(); ++l) {
    const int s = segments.link_scale[l];
    if (s < 0) continue;
    SegmentResult segment;
    segment.link = base.link(l).name;
    segment.parent = base.link(base.link(l).parent).name;
    segment.scale_name = segments.scale_names[s];
    segment.template_length_m = base.link(l).parent_from_joint.translation.norm();
    segment.length_m = model.link(l).parent_from_joint.translation.norm();
    segment.sigma_relative = uncertainty.scale_sigma[s];
    segment.determined =
        uncertainty.scale_sigma[s] < options.undetermined_ratio * options.bundle.scale_prior_sigma;
    if (!segment.determined) summary.undetermined.push_back("length of " + segment.link);
    summary.segments.push_back(segment);
  }
  phase("uncertainty");
  const std::vector<LinkGauge> gauges = UnobservableLinkRotations(base);
  std::vector<std::vector<std::string>> turning(base.num_links());
  for (int m = 0; m < base.num_markers(); ++m) {
    MarkerResult marker;
    marker.name = base.marker(m).name;
    marker.link = base.link(base.marker(m).link).name;
    marker.template_offset_known = !unknown[m];
    marker.template_offset = base.marker(m).marker_in_link;
    marker.offset = model.marker(m).marker_in_link;
    marker.sigma_m = uncertainty.offset_sigma_m[m];
    marker.determined =
        fit_stats.count[m] > 0 &&
        marker.sigma_m.maxCoeff() < options.undetermined_ratio * problem.offset_prior_sigma_m[m];
    const LinkGauge& gauge = gauges[base.marker(m).link];
    if (gauge.axes.cols() > 0 && base.marker(m).weight > 0) {
      const std::string& frame = base.link(gauge.frame_link).name;
      marker.unobservable_turn =
          "about the " + frame + " joint" + (gauge.axes.cols() == 3 ? " (any axis)" : "'s axis");
      turning[gauge.frame_link].push_back(marker.name);
      marker.determined = false;
    } else if (!marker.determined) {
      summary.undetermined.push_back("offset of " + marker.name);
    }
    marker.calibration_frames = static_cast<int>(fit_stats.count[m]);
    marker.calibration_rms_m = fit_stats.Rms(m);
    marker.calibration_max_m = fit_stats.count[m] > 0 ? fit_stats.max[m] : kNaN;
    marker.all_frames = static_cast<int>(all_stats.count[m]);
    marker.all_rms_m = all_stats.Rms(m);
    marker.all_max_m = all_stats.count[m] > 0 ? all_stats.max[m] : kNaN;
    summary.markers.push_back(marker);
  }
  for (int l = 0; l < base.num_links(); ++l) {
    if (turning[l].empty()) continue;
    std::string names;
    for (const std::string& name : turning[l]) names += (names.empty() ? "" : " ") + name;
    summary.undetermined.push_back("the zero of the " + base.link(l).name + " joint (" +
                                   std::to_string(gauges[l].axes.cols()) +
                                   " axes; it turns the offsets of " + names + ")");
  }
  for (const TrialMarkers& trial : trials) {
    if (!trial.absent_markers.empty()) {
      summary.warnings.push_back(trial.path + ": " + std::to_string(trial.absent_markers.size()) +
                                 " of the marker set's markers are absent");
    }
  }
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  result.summary = std::move(summary);
  return result;
}

}  // namespace mc
