#include "pipeline/subject/subject_mirror.h"

#include <algorithm>
#include <cmath>

#include "core/kinematics/kinematics.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "core/util/statistics.h"
#include "pipeline/subject/subject_segments.h"

namespace mc {
namespace {

// Joints between links a and b when one is an ancestor of the other
// (0: the same link), else -1.
int LinkSteps(const Model& model, int a, int b) {
  for (int pass = 0; pass < 2; ++pass, std::swap(a, b)) {
    int steps = 0;
    for (int l = a; l >= 0; l = model.link(l).parent, ++steps) {
      if (l == b) return steps;
    }
  }
  return -1;
}

double Rms2(double a, double b) { return std::sqrt(0.5 * (a * a + b * b)); }

// Both markers' disagreement with their twins in `model` (RMS of the two).
double PairDisagreement(const MirrorMap& mirror, const Model& model, int a, int b) {
  return Rms2(mirror.Disagreement(model, a, model.marker(a).marker_in_link),
              mirror.Disagreement(model, b, model.marker(b).marker_in_link));
}

// The weighted median of (value, weight) pairs.
double WeightedMedian(std::vector<std::pair<double, double>> values) {
  std::sort(values.begin(), values.end());
  double total = 0, sum = 0;
  for (const auto& v : values) total += v.second;
  for (const auto& [value, weight] : values) {
    sum += weight;
    if (sum >= 0.5 * total) return value;
  }
  return values.empty() ? NAN : values.back().first;
}

// Markers a's and b's positions in trials[first..] (MirrorRefusal::labels).
std::vector<Eigen::MatrixXd> PairLabels(const std::vector<TrialMarkers>& trials, int first, int a,
                                        int b) {
  std::vector<Eigen::MatrixXd> labels;
  for (size_t k = first; k < trials.size(); ++k) {
    const TrialMarkers& trial = trials[k];
    Eigen::MatrixXd pair(trial.num_frames, 6);
    for (int t = 0; t < trial.num_frames; ++t) {
      pair.row(t).head<3>() = trial.positions.row(static_cast<int64_t>(t) * trial.num_markers + a);
      pair.row(t).tail<3>() = trial.positions.row(static_cast<int64_t>(t) * trial.num_markers + b);
    }
    labels.push_back(std::move(pair));
  }
  return labels;
}

// The fraction of the frames where either marker is labeled, in either, whose
// labels differ between `before` and `now` (PairLabels of the same trials).
double ChangedFraction(const std::vector<Eigen::MatrixXd>& before,
                       const std::vector<Eigen::MatrixXd>& now) {
  if (before.size() != now.size()) return 1;
  int64_t labeled = 0, changed = 0;
  for (size_t k = 0; k < now.size(); ++k) {
    if (before[k].rows() != now[k].rows()) return 1;
    for (int64_t t = 0; t < now[k].rows(); ++t) {
      bool seen = false, differs = false;
      for (int m = 0; m < 2; ++m) {
        const auto x = before[k].row(t).segment<3>(3 * m), y = now[k].row(t).segment<3>(3 * m);
        const bool fx = x.allFinite(), fy = y.allFinite();
        seen = seen || fx || fy;
        differs = differs || fx != fy || (fx && x != y);
      }
      labeled += seen;
      changed += differs;
    }
  }
  return labeled > 0 ? static_cast<double>(changed) / labeled : 0;
}

// Every step-th frame of each trial, at most max_frames per trial (the
// mirror check's screen).
std::vector<TrialMarkers> ThinTrials(const std::vector<TrialMarkers>& trials, int max_frames) {
  std::vector<TrialMarkers> thin;
  for (const TrialMarkers& trial : trials) {
    TrialMarkers t = trial;
    const int step = std::max(1, (trial.num_frames + max_frames - 1) / max_frames);
    t.num_frames = (trial.num_frames + step - 1) / step;
    t.positions.resize(static_cast<int64_t>(t.num_frames) * t.num_markers, 3);
    for (int f = 0; f < t.num_frames; ++f) {
      t.positions.middleRows(static_cast<int64_t>(f) * t.num_markers, t.num_markers) =
          trial.Frame(f * step);
    }
    thin.push_back(std::move(t));
  }
  return thin;
}

bool Moved(double refused, double now, double fraction) {
  return std::abs(now - refused) > fraction * std::abs(refused);
}

struct Candidate {
  int a = -1, b = -1;
  double before = 0, after = 0;  // the twins' distances' misfit (MirrorExchange)
  double template_gain = 0;      // the exchange's change of the misfit to the template's
};

}  // namespace

void MirrorCheckOptions::Validate() const {
  Require(std::isfinite(min_misfit) && min_misfit > 0, "MirrorCheckOptions", "min_misfit",
          "must be > 0");
  Require(max_ratio > 0 && max_ratio < 1, "MirrorCheckOptions", "max_ratio", "must be in (0, 1)");
  Require(std::isfinite(distance_sigma_m) && distance_sigma_m > 0, "MirrorCheckOptions",
          "distance_sigma_m", "must be > 0");
  Require(std::isfinite(max_residual_growth) && max_residual_growth >= 1, "MirrorCheckOptions",
          "max_residual_growth", "must be >= 1");
  Require(std::isfinite(max_spread_m) && max_spread_m > 0, "MirrorCheckOptions", "max_spread_m",
          "must be > 0");
  Require(max_link_steps >= 0, "MirrorCheckOptions", "max_link_steps", "must be >= 0");
  Require(max_candidates >= 0, "MirrorCheckOptions", "max_candidates", "must be >= 0");
  Require(max_frames >= 1, "MirrorCheckOptions", "max_frames", "must be >= 1");
  Require(retry_label_fraction >= 0 && retry_label_fraction < 1, "MirrorCheckOptions",
          "retry_label_fraction", "must be in [0, 1)");
  Require(std::isfinite(retry_misfit_change) && retry_misfit_change >= 0, "MirrorCheckOptions",
          "retry_misfit_change", "must be >= 0");
  Require(std::isfinite(retry_margin) && retry_margin >= 0, "MirrorCheckOptions", "retry_margin",
          "must be >= 0");
  Require(screen_trial_frames >= 0, "MirrorCheckOptions", "screen_trial_frames",
          "must be >= 0 (0: no screen)");
  Require(screen_fit_frames >= 1, "MirrorCheckOptions", "screen_fit_frames", "must be >= 1");
  Require(screen_max_iterations >= 1, "MirrorCheckOptions", "screen_max_iterations",
          "must be >= 1");
  Require(std::isfinite(screen_max_growth) && screen_max_growth >= max_residual_growth,
          "MirrorCheckOptions", "screen_max_growth", "must be >= max_residual_growth");
}

double MirrorMap::Disagreement(const Model& model, int marker,
                               const Eigen::Vector3d& offset) const {
  if (twin[marker] < 0) return NAN;
  return (offset - mirrored[marker] * model.marker(twin[marker]).marker_in_link).norm();
}

MirrorMap MakeMirrorMap(const Model& template_model) {
  const Model& model = template_model;
  MirrorMap map;
  const int M = model.num_markers();
  map.twin.assign(M, -1);
  map.mirrored.assign(M, Eigen::Matrix3d::Identity());
  KinematicsData data(model);
  ForwardKinematics(model, model.DefaultPose(), &data);
  // Left-right directions, each turned to agree with the first.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const auto add = [&](const Eigen::Vector3d& d) { sum += sum.dot(d) < 0 ? -d : d; };
  // The directions of twin links' segments in the world: mirror images
  // whatever the template's lengths (its origins are not when the two sides'
  // lengths differ).
  const auto segment = [&](int l) -> Eigen::Vector3d {
    const Eigen::Vector3d t = model.link(l).parent_from_joint.translation;
    const int p = model.link(l).parent;
    if (p < 0 || t.norm() < 1e-9) return Eigen::Vector3d::Zero();
    return data.world_from_link_rotation[p] * t.normalized();
  };
  for (int l = 0; l < model.num_links(); ++l) {
    const int twin = model.FindLink(MirrorLinkName(model, model.link(l).name));
    if (twin > l) add(segment(l) - segment(twin));
  }
  std::vector<int> twin_of(M, -1);
  for (int m = 0; m < M; ++m) {
    twin_of[m] = model.FindMarker(MirrorMarkerName(model, model.marker(m).name));
  }
  if (sum.norm() < 1e-9) {
    for (int m = 0; m < M; ++m) {
      if (twin_of[m] > m) add(data.marker_in_world[m] - data.marker_in_world[twin_of[m]]);
    }
  }
  if (sum.norm() < 1e-9) return map;  // nothing mirrored: no twins
  map.normal = sum.normalized();
  const Eigen::Matrix3d S = Eigen::Matrix3d::Identity() - 2 * map.normal * map.normal.transpose();
  for (int m = 0; m < M; ++m) {
    const int t = twin_of[m];
    if (t < 0 || t == m || model.marker(m).weight <= 0 || model.marker(t).weight <= 0) continue;
    map.twin[m] = t;
    map.mirrored[m] = data.world_from_link_rotation[model.marker(m).link].transpose() * S *
                      data.world_from_link_rotation[model.marker(t).link];
    map.num_pairs += t > m;
  }
  return map;
}

void ExchangeMarkers(TrialMarkers* trial, int a, int b) {
  for (int t = 0; t < trial->num_frames; ++t) {
    trial->positions.row(static_cast<int64_t>(t) * trial->num_markers + a)
        .swap(trial->positions.row(static_cast<int64_t>(t) * trial->num_markers + b));
  }
}

MirrorCheckResult CheckMirrorExchanges(const SubjectTemplate& subject_template,
                                       const MirrorMap& mirror, std::vector<TrialMarkers>* trials,
                                       int first, SubjectCalibrationResult calibrated,
                                       const SubjectCalibrationOptions& calibration,
                                       const MirrorCheckOptions& options, int round,
                                       MirrorHistory* history) {
  options.Validate();
  MirrorHistory none;
  if (history == nullptr) history = &none;
  const std::vector<std::pair<int, int>>& done = history->exchanged;
  MirrorCheckResult result;
  const Model& model = calibrated.model;
  const Model& reference = subject_template.model;
  const int M = model.num_markers();
  // The median distance between two markers' labeled points over (at most
  // max_frames per trial of) the unlabeled trials' frames, and its spread
  // (1.4826 x the median absolute deviation); NaN when never both seen.
  // Cached: the same pairs come back for many candidates.
  struct Distance {
    double median = -1, spread = 0;
  };
  std::vector<Distance> distances(static_cast<size_t>(M) * M);
  const auto distance = [&](int i, int j) -> const Distance& {
    Distance& d = distances[static_cast<size_t>(std::min(i, j)) * M + std::max(i, j)];
    if (d.median >= 0 || std::isnan(d.median)) return d;
    std::vector<double> values;
    for (size_t k = first; k < trials->size(); ++k) {
      const TrialMarkers& trial = (*trials)[k];
      const int step =
          std::max(1, (trial.num_frames + options.max_frames - 1) / options.max_frames);
      for (int t = 0; t < trial.num_frames; t += step) {
        const auto row = [&](int m) {
          return trial.positions.row(static_cast<int64_t>(t) * trial.num_markers + m);
        };
        if (row(i).allFinite() && row(j).allFinite()) values.push_back((row(i) - row(j)).norm());
      }
    }
    if (values.empty()) {
      d.median = NAN;
      return d;
    }
    d.median = Median(values, 0.0);
    for (double& v : values) v = std::abs(v - d.median);
    d.spread = 1.4826 * Median(values, 0.0);
    return d;
  };
  KinematicsData data(reference);
  ForwardKinematics(reference, reference.DefaultPose(), &data);
  const auto template_distance = [&](int i, int j) {
    return (data.marker_in_world[i] - data.marker_in_world[j]).norm();
  };
  // Candidates: two markers with twins (not each other's), on one link or
  // on neighbouring ones. Judged by the data, not the calibration (a link
  // with one marker, a hand, leaves its offset loosely fixed): the median
  // distances to the markers on the links around them against their twins'
  // to the mirror images, as labeled and exchanged.
  std::vector<Candidate> candidates;
  for (int a = 0; a < M; ++a) {
    for (int b = a + 1; b < M; ++b) {
      const int ta = mirror.twin[a], tb = mirror.twin[b];
      if (ta < 0 || tb < 0 || ta == b) continue;
      const int la = model.marker(a).link, lb = model.marker(b).link;
      const int steps = LinkSteps(model, la, lb);
      if (steps < 0 || steps > options.max_link_steps) continue;
      if (std::find(done.begin(), done.end(), std::make_pair(a, b)) != done.end()) continue;
      // Per neighbour and marker, the misfit in units of the twin
      // distance's spread (with distance_sigma_m added), and their median
      // weighted by 1 / that squared: a neighbour rigid with the twin says
      // most, and neighbours placed differently on the two sides (Vicon sets
      // place upper-arm and forearm markers asymmetrically on purpose) or
      // moving differently across a joint are outvoted.
      std::vector<std::pair<double, double>> before, after, fit_before, fit_after;
      for (int c = 0; c < M; ++c) {
        const int tc = mirror.twin[c];
        if (c == a || c == b || tc < 0 || tc == a || tc == b || c == ta || c == tb) continue;
        const int lc = model.marker(c).link;
        const int near_a = LinkSteps(model, la, lc), near_b = LinkSteps(model, lb, lc);
        if ((near_a < 0 || near_a > options.max_link_steps) &&
            (near_b < 0 || near_b > options.max_link_steps))
          continue;
        const Distance &ac = distance(a, c), &bc = distance(b, c), &tac = distance(ta, tc),
                       &tbc = distance(tb, tc);
        if (!std::isfinite(ac.median + bc.median + tac.median + tbc.median)) continue;
        const double sa = std::hypot(tac.spread, options.distance_sigma_m),
                     sb = std::hypot(tbc.spread, options.distance_sigma_m);
        const double wa = 1 / (sa * sa), wb = 1 / (sb * sb);
        // Only neighbours (nearly) rigid with the twin: across a moving
        // joint the two sides' distances differ as the sides move.
        const bool rigid_a = tac.spread <= options.max_spread_m,
                   rigid_b = tbc.spread <= options.max_spread_m;
        if (rigid_a) {
          before.emplace_back(std::abs(ac.median - tac.median) / sa, wa);
          after.emplace_back(std::abs(bc.median - tac.median) / sa, wa);
        }
        if (rigid_b) {
          before.emplace_back(std::abs(bc.median - tbc.median) / sb, wb);
          after.emplace_back(std::abs(ac.median - tbc.median) / sb, wb);
        }
        if (rigid_a) {
          fit_before.emplace_back(std::abs(ac.median - template_distance(a, c)) / sa, wa);
          fit_after.emplace_back(std::abs(bc.median - template_distance(a, c)) / sa, wa);
        }
        if (rigid_b) {
          fit_before.emplace_back(std::abs(bc.median - template_distance(b, c)) / sb, wb);
          fit_after.emplace_back(std::abs(ac.median - template_distance(b, c)) / sb, wb);
        }
      }
      if (before.empty()) continue;
      Candidate cand{a, b, WeightedMedian(before), WeightedMedian(after)};
      cand.template_gain = WeightedMedian(fit_after) - WeightedMedian(fit_before);
      MC_LOG(kDebug) << "mirror pair " << model.marker(a).name << " " << model.marker(b).name
                     << ": twins' distances misfit " << cand.before << " -> " << cand.after
                     << ", template " << cand.template_gain;
      if (cand.before > options.min_misfit && cand.after < options.max_ratio * cand.before)
        candidates.push_back(cand);
    }
  }
  // Exchanging a pair or its twins makes the two sides agree alike: of the
  // two, the side whose exchange brings its distances nearer the
  // template's is tried first, the other when the calibration refuses it.
  // Pairs by the better ratio of the two.
  const auto twin_pair = [&](const Candidate& c) {
    return std::make_pair(std::min(mirror.twin[c.a], mirror.twin[c.b]),
                          std::max(mirror.twin[c.a], mirror.twin[c.b]));
  };
  std::vector<double> key(candidates.size());
  for (size_t k = 0; k < candidates.size(); ++k) {
    key[k] = candidates[k].after / candidates[k].before;
    for (const Candidate& o : candidates) {
      if (std::make_pair(o.a, o.b) == twin_pair(candidates[k]))
        key[k] = std::min(key[k], o.after / o.before);
    }
  }
  std::vector<size_t> order(candidates.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](size_t x, size_t y) {
    if (key[x] != key[y]) return key[x] < key[y];
    return candidates[x].template_gain < candidates[y].template_gain;
  });
  std::vector<Candidate> kept;
  for (size_t k : order) kept.push_back(candidates[k]);
  // Best first, each recalibrated; a marker once exchanged (or its twin)
  // is not tried again.
  std::vector<char> used(M, 0);
  int tried = 0;
  // The screen (MirrorCheckOptions::screen_trial_frames): cheap fits on
  // thinned trials, the one without an exchange made at the first
  // candidate and replaced by an accepted exchange's.
  const bool screen = options.screen_trial_frames > 0 && calibration.frame_ranges.empty();
  SubjectCalibrationOptions screen_calibration = calibration;
  screen_calibration.max_frames = std::min(calibration.max_frames, options.screen_fit_frames);
  screen_calibration.bundle.max_iterations =
      std::min(calibration.bundle.max_iterations, options.screen_max_iterations);
  std::vector<TrialMarkers> screen_trials;
  double screen_rms = -1;
  for (const Candidate& c : kept) {
    if (tried >= options.max_candidates) break;
    if (used[c.a] || used[c.b]) continue;
    // Refused before: the same labels and distances would get the same
    // recalibration and the same refusal (its other labels hardly matter:
    // the exchange's effect on the fit is the pair's).
    const auto refusal =
        std::find_if(history->refused.begin(), history->refused.end(),
                     [&](const MirrorRefusal& r) { return r.a == c.a && r.b == c.b; });
    if (refusal != history->refused.end()) {
      const double changed = ChangedFraction(refusal->labels, PairLabels(*trials, first, c.a, c.b));
      const bool narrow =
          refusal->residual_growth < options.max_residual_growth + options.retry_margin;
      const bool moved = Moved(refusal->distances_before, c.before, options.retry_misfit_change) ||
                         Moved(refusal->distances_after, c.after, options.retry_misfit_change);
      if (!narrow && !moved && changed <= options.retry_label_fraction) {
        MC_LOG(kDebug) << "mirror check: " << model.marker(c.a).name << " <-> "
                       << model.marker(c.b).name << ": refused in round " << refusal->round
                       << " on the same evidence (labels " << 100 * changed << " % changed, misfit "
                       << c.before << " -> " << c.after << "): kept";
        result.skipped.push_back({model.marker(c.a).name, model.marker(c.b).name, round,
                                  refusal->round, c.before, c.after, changed});
        continue;
      }
    }
    ++tried;
    MirrorExchange exchange;
    exchange.round = round;
    exchange.marker_a = model.marker(c.a).name;
    exchange.marker_b = model.marker(c.b).name;
    exchange.distances_before = c.before;
    exchange.distances_after = c.after;
    // Against the calibration as it stands now (after earlier exchanges).
    exchange.offsets_before_m = PairDisagreement(mirror, calibrated.model, c.a, c.b);
    exchange.residual_before_m = calibrated.summary.all_frames_rms_m;
    std::vector<TrialMarkers> screen_swapped;
    double screen_offsets_m = 0;
    if (screen) {
      if (screen_rms < 0) {
        screen_trials = ThinTrials(*trials, options.screen_trial_frames);
        screen_rms = CalibrateSubject(subject_template, screen_trials, screen_calibration)
                         .summary.all_frames_rms_m;
        ++result.fits;
      }
      screen_swapped = screen_trials;
      for (size_t i = first; i < screen_swapped.size(); ++i)
        ExchangeMarkers(&screen_swapped[i], c.a, c.b);
      const SubjectCalibrationResult cheap =
          CalibrateSubject(subject_template, screen_swapped, screen_calibration);
      ++result.fits;
      exchange.screen_before_m = screen_rms;
      exchange.screen_after_m = cheap.summary.all_frames_rms_m;
      screen_offsets_m = PairDisagreement(mirror, cheap.model, c.a, c.b);
      exchange.screened = exchange.screen_after_m > options.screen_max_growth * screen_rms;
      MC_LOG(kDebug) << "mirror check screen: " << exchange.marker_a << " <-> " << exchange.marker_b
                     << ": RMS " << 1e3 * screen_rms << " -> " << 1e3 * exchange.screen_after_m
                     << " mm" << (exchange.screened ? ": refused" : ": recalibrating");
    }
    std::vector<TrialMarkers> swapped;  // only a recalibrated candidate needs the trials swapped
    SubjectCalibrationResult with;
    if (exchange.screened) {
      exchange.offsets_after_m = screen_offsets_m;
      exchange.residual_before_m = exchange.screen_before_m;
      exchange.residual_after_m = exchange.screen_after_m;
    } else {
      swapped = *trials;
      for (size_t i = first; i < swapped.size(); ++i) ExchangeMarkers(&swapped[i], c.a, c.b);
      with = CalibrateSubject(subject_template, swapped, calibration);
      ++result.fits;
      exchange.offsets_after_m = PairDisagreement(mirror, with.model, c.a, c.b);
      exchange.residual_after_m = with.summary.all_frames_rms_m;
      // The offsets are no test: a joint zero the data leave undetermined
      // turns a link's offsets (CMU's hands), the distances are blind to it.
      exchange.accepted =
          exchange.residual_after_m <= options.max_residual_growth * exchange.residual_before_m;
    }
    MC_LOG(kDebug) << "mirror check: " << exchange.marker_a << " <-> " << exchange.marker_b
                   << ": twins' distances misfit " << c.before << " -> " << c.after << ", offsets "
                   << 1e3 * exchange.offsets_before_m << " -> " << 1e3 * exchange.offsets_after_m
                   << " mm; RMS " << 1e3 * exchange.residual_before_m << " -> "
                   << 1e3 * exchange.residual_after_m
                   << " mm: " << (exchange.accepted ? "exchanged" : "kept");
    if (exchange.accepted) {
      *trials = std::move(swapped);
      if (screen) {
        screen_trials = std::move(screen_swapped);
        screen_rms = exchange.screen_after_m;
      }
      calibrated = std::move(with);
      for (const int m : {c.a, c.b, mirror.twin[c.a], mirror.twin[c.b]}) used[m] = 1;
      result.exchanged.emplace_back(c.a, c.b);
      history->exchanged.emplace_back(c.a, c.b);
      history->refused.erase(
          std::remove_if(history->refused.begin(), history->refused.end(),
                         [&](const MirrorRefusal& r) { return r.a == c.a && r.b == c.b; }),
          history->refused.end());
    } else {
      MirrorRefusal refused{c.a,
                            c.b,
                            round,
                            c.before,
                            c.after,
                            exchange.residual_after_m / exchange.residual_before_m,
                            PairLabels(*trials, first, c.a, c.b)};
      if (refusal != history->refused.end()) {
        *refusal = std::move(refused);
      } else {
        history->refused.push_back(std::move(refused));
      }
    }
    result.tried.push_back(exchange);
  }
  result.calibrated = std::move(calibrated);
  return result;
}

}  // namespace mc
