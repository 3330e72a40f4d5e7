#include "pipeline/subject/subject_limits.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "core/util/log.h"
#include "core/util/options_check.h"

namespace mc {
namespace {

// How far q lies past the limit on one side (> 0 past it).
double Excess(const Dof& dof, bool upper, double q) {
  return upper ? q - dof.upper : dof.lower - q;
}

struct Candidate {
  int dof = 0;
  bool upper = true;
  int fitted_frames = 0;
  double farthest = 0;  // excess in the joint fit
};

}  // namespace

void LimitWideningOptions::Validate() const {
  Require(std::isfinite(min_excess) && min_excess > 0, "LimitWideningOptions", "min_excess",
          "must be > 0 (rad or m past the limit)");
  Require(min_frames >= 1, "LimitWideningOptions", "min_frames", "must be >= 1");
  Require(min_frame_fraction >= 0 && min_frame_fraction <= 1, "LimitWideningOptions",
          "min_frame_fraction", "must be in [0, 1]");
  Require(std::isfinite(margin_rad) && margin_rad >= 0, "LimitWideningOptions", "margin_rad",
          "must be >= 0");
  Require(std::isfinite(margin_m) && margin_m >= 0, "LimitWideningOptions", "margin_m",
          "must be >= 0");
  Require(std::isfinite(probe_rad) && probe_rad > 0, "LimitWideningOptions", "probe_rad",
          "must be > 0");
  Require(std::isfinite(probe_m) && probe_m > 0, "LimitWideningOptions", "probe_m", "must be > 0");
  Require(std::isfinite(max_fit_rms_m) && max_fit_rms_m > 0, "LimitWideningOptions",
          "max_fit_rms_m", "must be > 0");
  Require(min_improvement > 0 && min_improvement < 1, "LimitWideningOptions", "min_improvement",
          "must be in (0, 1)");
}

std::vector<WidenedLimit> WidenPressedLimits(const std::vector<Eigen::VectorXd>& fitted_poses,
                                             const std::vector<TrialMarkers>& trials,
                                             const FramePoseOptions& pose_options, int threads,
                                             const LimitWideningOptions& options, Model* model,
                                             std::vector<FrameCandidate>* all_frames) {
  options.Validate();
  double sum = 0;
  for (const FrameCandidate& f : *all_frames) sum += f.rms_residual_m * f.rms_residual_m;
  const double fit_rms = all_frames->empty() ? 0 : std::sqrt(sum / all_frames->size());
  if (fit_rms > options.max_fit_rms_m) {
    MC_LOG(kDebug) << "joint limits: not widened, the calibrated model fits the trial to "
                   << 1e3 * fit_rms << " mm RMS only";
    return {};
  }
  const int need = std::max(options.min_frames,
                            static_cast<int>(std::ceil(options.min_frame_fraction *
                                                       static_cast<double>(fitted_poses.size()))));
  // 1. Pressed: past the limit in the joint fit against the bound's cost,
  // or held at it by the IK (which keeps the limits) in many frames.
  const int need_all = std::max(
      options.min_frames, static_cast<int>(std::ceil(options.min_frame_fraction *
                                                     static_cast<double>(all_frames->size()))));
  std::vector<Candidate> candidates;
  for (int d = 0; d < model->num_dof(); ++d) {
    const Dof& dof = model->dof(d);
    for (const bool upper : {false, true}) {
      if (!std::isfinite(upper ? dof.upper : dof.lower)) continue;
      Candidate c{d, upper, 0, 0.0};
      for (const Eigen::VectorXd& q : fitted_poses) {
        const double e = Excess(dof, upper, q[d]);
        if (e > options.min_excess) ++c.fitted_frames;
        c.farthest = std::max(c.farthest, e);
      }
      int held = 0;
      for (const FrameCandidate& f : *all_frames) held += Excess(dof, upper, f.q[d]) > -1e-6;
      if (c.fitted_frames >= need || held >= need_all) {
        MC_LOG(kDebug) << "joint limit " << dof.name << (upper ? " upper" : " lower")
                       << ": the joint fit past it in " << c.fitted_frames << " of "
                       << fitted_poses.size() << " frames (farthest " << c.farthest
                       << "), the IK at it in " << held << " of " << all_frames->size();
        candidates.push_back(c);
      }
    }
  }
  if (candidates.empty()) return {};

  // 2. The IK through every frame with those limits opened by a probe.
  Model probe = *model;
  for (const Candidate& c : candidates) {
    Dof& dof = probe.mutable_dof(c.dof);
    const double open = c.farthest + (dof.rotational ? options.probe_rad : options.probe_m);
    (c.upper ? dof.upper : dof.lower) += c.upper ? open : -open;
  }
  const std::vector<FrameCandidate> wide =
      SolveFramePoses(probe, trials, pose_options, threads, all_frames);
  std::map<std::pair<int, int>, const FrameCandidate*> at_limit;
  for (const FrameCandidate& f : *all_frames) at_limit[{f.trial, f.frame}] = &f;

  // 3. Kept where the frames past the old limit fit clearly better: the
  // limit then moves to the farthest excess (fit or IK) plus the margin.
  std::vector<WidenedLimit> out;
  Model result = *model;
  for (const Candidate& c : candidates) {
    const Dof& dof = model->dof(c.dof);
    WidenedLimit w;
    w.coordinate = dof.name;
    w.upper = c.upper;
    w.rotational = dof.rotational;
    w.template_limit = c.upper ? dof.upper : dof.lower;
    w.fitted_frames = c.fitted_frames;
    double before = 0, after = 0, farthest = c.farthest;
    for (const FrameCandidate& f : wide) {
      const auto it = at_limit.find({f.trial, f.frame});
      const double e = Excess(dof, c.upper, f.q[c.dof]);
      if (it == at_limit.end() || e <= options.min_excess) continue;
      ++w.frames;
      farthest = std::max(farthest, e);
      before += it->second->rms_residual_m * it->second->rms_residual_m;
      after += f.rms_residual_m * f.rms_residual_m;
    }
    if (w.frames > 0) {
      w.rms_at_limit_m = std::sqrt(before / w.frames);
      w.rms_widened_m = std::sqrt(after / w.frames);
    }
    const double open = farthest + (dof.rotational ? options.margin_rad : options.margin_m);
    w.limit = w.template_limit + (c.upper ? open : -open);
    const bool kept = w.frames >= options.min_frames &&
                      w.rms_widened_m <= (1 - options.min_improvement) * w.rms_at_limit_m;
    MC_LOG(kDebug) << "joint limit " << dof.name << (c.upper ? " upper " : " lower ")
                   << w.template_limit << ": past it in " << w.frames << " frames by IK, RMS "
                   << 1e3 * w.rms_at_limit_m << " -> " << 1e3 * w.rms_widened_m << " mm there: "
                   << (kept ? "widened to " + std::to_string(w.limit) : std::string("kept"));
    if (!kept) continue;
    Dof& target = result.mutable_dof(c.dof);
    (c.upper ? target.upper : target.lower) = w.limit;
    out.push_back(w);
  }
  if (out.empty()) return out;
  *all_frames = SolveFramePoses(result, trials, pose_options, threads, &wide);
  *model = std::move(result);
  return out;
}

}  // namespace mc
