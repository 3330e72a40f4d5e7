#include "pipeline/subject/subject_frames.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>

#include "core/geometry/rigid_fit.h"
#include "core/kinematics/marker_ik.h"
#include "core/util/error.h"
#include "core/util/parallel.h"
#include "core/util/statistics.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A warm-started fit this much worse than the trial's recent fits (and over
// kJumpMinRms) is redone from the rigidly placed default pose.
constexpr double kJumpRatio = 3.0;
constexpr double kJumpMinRms = 0.02;  // m

int PresentMarkers(const Model& model, const Eigen::Ref<const MarkerPositions>& targets) {
  int n = 0;
  for (int m = 0; m < model.num_markers(); ++m) {
    n += model.marker(m).weight > 0 && targets.row(m).allFinite();
  }
  return n;
}

}  // namespace

TrialMarkers MatchTrialMarkers(const Model& model, const std::vector<std::string>& file_names,
                               const std::vector<double>& file_positions, int num_frames,
                               const std::string& path) {
  TrialMarkers trial;
  trial.path = path;
  trial.num_frames = num_frames;
  trial.num_markers = model.num_markers();
  trial.positions =
      MarkerPositions::Constant(static_cast<int64_t>(num_frames) * model.num_markers(), 3, kNaN);
  std::map<std::string, int> file_index;
  for (int i = 0; i < static_cast<int>(file_names.size()); ++i) {
    file_index[file_names[i]] = i;
    if (model.FindMarker(file_names[i]) < 0) trial.ignored_markers.push_back(file_names[i]);
  }
  int weighted = 0, found = 0;
  const int file_markers = static_cast<int>(file_names.size());
  for (int m = 0; m < model.num_markers(); ++m) {
    const bool counts = model.marker(m).weight > 0;
    weighted += counts;
    auto it = file_index.find(model.marker(m).name);
    if (it == file_index.end()) {
      trial.absent_markers.push_back(model.marker(m).name);
      continue;
    }
    found += counts;
    for (int t = 0; t < num_frames; ++t) {
      const double* p = &file_positions[3 * (static_cast<int64_t>(t) * file_markers + it->second)];
      trial.positions.row(static_cast<int64_t>(t) * model.num_markers() + m) =
          Eigen::RowVector3d(p[0], p[1], p[2]);
    }
  }
  if (2 * found < weighted) {
    std::string absent;
    for (size_t i = 0; i < trial.absent_markers.size(); ++i) {
      if (i == 12) {
        absent += ", ... (" + std::to_string(trial.absent_markers.size()) + " in all)";
        break;
      }
      absent += (i ? ", " : "") + trial.absent_markers[i];
    }
    throw InputError(path, "/labels/marker_names",
                     "the trial has only " + std::to_string(found) + " of the marker set's " +
                         std::to_string(weighted) + " markers (absent: " + absent + ")",
                     "pass the marker set that names this trial's markers (--markers), or "
                     "import the trial with its subject prefix stripped (mc-import "
                     "--strip-subject-prefix)");
  }
  return trial;
}

Eigen::VectorXd PlaceDefaultPose(const Model& model,
                                 const Eigen::Ref<const MarkerPositions>& targets) {
  Eigen::VectorXd q = model.DefaultPose();
  if (model.num_links() == 0 || model.link(0).joint.type != JointType::kFree) return q;
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  std::vector<Eigen::Vector3d> source, target;
  auto gather = [&](bool near_root) {
    source.clear();
    target.clear();
    for (int m = 0; m < model.num_markers(); ++m) {
      const int link = model.marker(m).link;
      const bool is_near = link == 0 || model.link(link).parent == 0;
      if ((near_root && !is_near) || !targets.row(m).allFinite() || model.marker(m).weight <= 0) {
        continue;
      }
      source.push_back(data.marker_in_world[m]);
      target.push_back(targets.row(m).transpose());
    }
  };
  gather(true);
  std::optional<RigidFit> fit = FitRigid(source, target);
  if (!fit) {
    gather(false);
    fit = FitRigid(source, target);
    if (!fit) return q;
  }
  // world_from_root' = motion * world_from_root = parent_from_joint * T(q).
  const Rigid3d world_from_root(data.world_from_link_rotation[0], data.link_origin_in_world[0]);
  const Rigid3d joint_motion =
      model.link(0).parent_from_joint.Inverse() * fit->ToRigid3d() * world_from_root;
  q.segment<3>(0) = joint_motion.translation;
  q.segment<3>(3) = RotationVectorNear(joint_motion.rotation.toRotationMatrix(), q.segment<3>(3));
  return q;
}

std::vector<FrameCandidate> SolveFramePoses(const Model& model,
                                            const std::vector<TrialMarkers>& trials,
                                            const FramePoseOptions& options, int threads,
                                            const std::vector<FrameCandidate>* seeds) {
  int weighted = 0;
  for (const Marker& marker : model.markers()) weighted += marker.weight > 0;
  const int min_markers =
      std::max(3, static_cast<int>(std::ceil(options.min_marker_fraction * weighted - 1e-9)));
  std::vector<std::vector<FrameCandidate>> per_trial(trials.size());
  ParallelFor(0, static_cast<int64_t>(trials.size()), std::max(1, threads), [&](int64_t i, int) {
    const TrialMarkers& trial = trials[i];
    std::vector<int> rows;
    if (options.frame_ranges.empty()) {
      for (int t = 0; t < trial.num_frames; ++t) rows.push_back(t);
    } else {
      rows = ParseFrameRanges(options.frame_ranges, trial.num_frames);
    }
    std::map<int, const Eigen::VectorXd*> seed_of;  // frame -> seed pose
    if (seeds != nullptr) {
      for (const FrameCandidate& c : *seeds) {
        if (c.trial == static_cast<int>(i)) seed_of[c.frame] = &c.q;
      }
    }
    MarkerIkWorkspace workspace(model);
    MarkerIkOptions ik;
    ik.max_iterations = 50;
    // One sweep through `order` (step +1 forward, -1 backward), each frame
    // warm-started from its neighbour when that was solved.
    const auto sweep = [&](const std::vector<int>& order, int step) {
      std::vector<FrameCandidate> out;
      MarkerIkSummary summary;
      Eigen::VectorXd q;
      bool have_previous = false;
      int previous_row = -2;
      double recent_rms = 0;
      for (const int t : order) {
        const auto targets = trial.Frame(t);
        const int present = PresentMarkers(model, targets);
        if (present < min_markers) {
          have_previous = false;
          continue;
        }
        const bool warm = have_previous && t == previous_row + step;
        if (!warm) q = PlaceDefaultPose(model, targets);
        SolveMarkerIk(model, ik, targets, &q, &workspace, &summary);
        double rms = summary.rms_residual_m;
        if (warm && rms > kJumpMinRms && rms > kJumpRatio * recent_rms) {
          Eigen::VectorXd restart = PlaceDefaultPose(model, targets);
          MarkerIkSummary restart_summary;
          SolveMarkerIk(model, ik, targets, &restart, &workspace, &restart_summary);
          if (restart_summary.rms_residual_m < rms) {
            q = restart;
            rms = restart_summary.rms_residual_m;
          }
        }
        if (const auto seed = seed_of.find(t); seed != seed_of.end()) {
          Eigen::VectorXd from_seed = *seed->second;
          MarkerIkSummary seed_summary;
          SolveMarkerIk(model, ik, targets, &from_seed, &workspace, &seed_summary);
          if (!(seed_summary.rms_residual_m >= rms)) {
            q = from_seed;
            rms = seed_summary.rms_residual_m;
          }
        }
        if (!std::isfinite(rms) || !q.allFinite()) {
          have_previous = false;
          continue;
        }
        recent_rms = have_previous ? 0.9 * recent_rms + 0.1 * rms : rms;
        have_previous = true;
        previous_row = t;
        FrameCandidate candidate;
        candidate.trial = static_cast<int>(i);
        candidate.frame = t;
        candidate.num_markers = present;
        candidate.rms_residual_m = rms;
        candidate.q = q;
        out.push_back(std::move(candidate));
      }
      return out;
    };
    per_trial[i] = sweep(rows, 1);
    if (seed_of.empty()) return;
    // With seeds, backward too: a wrong minimum reached before the first
    // seeded frame (a warm start carries it forward) is met from the seed
    // side; per frame the better fit is kept.
    const std::vector<int> reversed(rows.rbegin(), rows.rend());
    std::vector<FrameCandidate> backward = sweep(reversed, -1);
    std::reverse(backward.begin(), backward.end());
    std::vector<FrameCandidate> merged;
    size_t b = 0;
    for (FrameCandidate& f : per_trial[i]) {
      while (b < backward.size() && backward[b].frame < f.frame)
        merged.push_back(std::move(backward[b++]));
      if (b < backward.size() && backward[b].frame == f.frame) {
        merged.push_back(backward[b].rms_residual_m < f.rms_residual_m ? std::move(backward[b])
                                                                       : std::move(f));
        ++b;
      } else {
        merged.push_back(std::move(f));
      }
    }
    while (b < backward.size()) merged.push_back(std::move(backward[b++]));
    per_trial[i] = std::move(merged);
  });
  std::vector<FrameCandidate> all;
  for (auto& list : per_trial) {
    for (auto& c : list) all.push_back(std::move(c));
  }
  return all;
}

std::vector<int> SelectCoverageFrames(const Model& model,
                                      const std::vector<FrameCandidate>& candidates, int max_frames,
                                      double max_residual_ratio) {
  std::vector<int> usable;
  if (candidates.empty()) return usable;
  std::vector<double> residuals;
  for (const FrameCandidate& c : candidates) residuals.push_back(c.rms_residual_m);
  const double limit = max_residual_ratio * MedianInPlace(std::span<double>(residuals));
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) {
    if (candidates[i].rms_residual_m <= limit) usable.push_back(i);
  }
  if (static_cast<int>(usable.size()) <= max_frames) return usable;

  // Non-root coordinates only: where the subject stands does not matter.
  const int first = model.num_links() > 0 ? model.link(0).num_dof : 0;
  const int dims = model.num_dof() - first;
  const Eigen::VectorXd reference = model.DefaultPose();
  Eigen::MatrixXd features(dims, usable.size());
  for (size_t k = 0; k < usable.size(); ++k) {
    features.col(k) = Difference(model, reference, candidates[usable[k]].q).tail(dims);
  }
  int start = 0;
  for (size_t k = 1; k < usable.size(); ++k) {
    if (candidates[usable[k]].rms_residual_m < candidates[usable[start]].rms_residual_m) {
      start = static_cast<int>(k);
    }
  }
  std::vector<double> nearest(usable.size(), std::numeric_limits<double>::infinity());
  std::vector<int> chosen;
  int next = start;
  while (static_cast<int>(chosen.size()) < max_frames) {
    chosen.push_back(next);
    nearest[next] = -1;
    double best = -1;
    int best_index = -1;
    for (size_t k = 0; k < usable.size(); ++k) {
      if (nearest[k] < 0) continue;
      nearest[k] = std::min(nearest[k], (features.col(k) - features.col(next)).squaredNorm());
      if (nearest[k] > best) {
        best = nearest[k];
        best_index = static_cast<int>(k);
      }
    }
    if (best_index < 0) break;
    next = best_index;
  }
  std::vector<int> result;
  for (int k : chosen) result.push_back(usable[k]);
  std::sort(result.begin(), result.end());
  return result;
}

std::vector<int64_t> DropStrayPositions(const Model& model, double min_excess_m,
                                        TrialMarkers* trial) {
  const int M = model.num_markers();
  std::vector<int> markers;
  for (int m = 0; m < M; ++m) {
    if (model.marker(m).weight > 0) markers.push_back(m);
  }
  const int n = static_cast<int>(markers.size());
  // Neighbours: the same link, or one link the other's parent.
  const auto near = [&](int a, int b) {
    const int la = model.marker(a).link, lb = model.marker(b).link;
    return la == lb || model.link(la).parent == lb || model.link(lb).parent == la;
  };
  Eigen::MatrixXd median = Eigen::MatrixXd::Constant(n, n, kNaN);
  std::vector<double> d;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!near(markers[a], markers[b])) continue;
      d.clear();
      for (int t = 0; t < trial->num_frames; ++t) {
        const auto f = trial->Frame(t);
        if (f.row(markers[a]).allFinite() && f.row(markers[b]).allFinite())
          d.push_back((f.row(markers[a]) - f.row(markers[b])).norm());
      }
      if (!d.empty()) median(a, b) = median(b, a) = MedianInPlace(std::span<double>(d));
    }
  }
  std::vector<int64_t> dropped(M, 0);
  std::vector<int> stray;
  for (int t = 0; t < trial->num_frames; ++t) {
    const auto f = trial->Frame(t);
    stray.clear();
    for (int a = 0; a < n; ++a) {
      if (!f.row(markers[a]).allFinite()) continue;
      int seen = 0, off = 0;
      for (int b = 0; b < n; ++b) {
        if (b == a || !std::isfinite(median(a, b)) || !f.row(markers[b]).allFinite()) continue;
        ++seen;
        const double distance = (f.row(markers[a]) - f.row(markers[b])).norm();
        off += distance > 2 * median(a, b) && distance > median(a, b) + min_excess_m;
      }
      // Most of at least two: one stray neighbour cannot condemn a marker.
      if (seen >= 2 && 2 * off > seen) stray.push_back(markers[a]);
    }
    for (const int m : stray) {
      trial->positions.row(static_cast<int64_t>(t) * M + m).setConstant(kNaN);
      ++dropped[m];
    }
  }
  return dropped;
}

std::vector<int> ParseFrameRanges(const std::string& text, int num_frames) {
  std::vector<int> rows;
  size_t begin = 0;
  auto bad = [&](const std::string& part) {
    throw UsageError("--frames " + text + ": '" + part +
                     "' is not a row range; use A:B (rows A to B-1), A: (to the end) or A, "
                     "separated by commas");
  };
  while (begin <= text.size()) {
    size_t end = text.find(',', begin);
    if (end == std::string::npos) end = text.size();
    const std::string part = text.substr(begin, end - begin);
    const size_t colon = part.find(':');
    auto number = [&](const std::string& s, long fallback) -> long {
      if (s.empty()) return fallback;
      char* stop = nullptr;
      const long value = std::strtol(s.c_str(), &stop, 10);
      if (stop != s.c_str() + s.size() || value < 0) bad(part);
      return value;
    };
    if (part.empty()) bad(part);
    long first, last;
    if (colon == std::string::npos) {
      first = number(part, -1);
      last = first + 1;
    } else {
      first = number(part.substr(0, colon), 0);
      last = number(part.substr(colon + 1), num_frames);
    }
    if (last < first) bad(part);
    for (long r = first; r < std::min<long>(last, num_frames); ++r)
      rows.push_back(static_cast<int>(r));
    begin = end + 1;
  }
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  return rows;
}

}  // namespace mc
