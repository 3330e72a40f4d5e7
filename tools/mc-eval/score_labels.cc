#include "tools/mc-eval/score_labels.h"

#include <cmath>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "formats/subject/model_file.h"

namespace mc {
namespace {

// Runs of wrong frames of one marker or link, frame by frame.
struct RunCounter {
  WrongRuns runs;
  int64_t current = 0;
  void Frame(int64_t f, bool wrong) {
    if (wrong) {
      ++current;
      ++runs.frames;
      return;
    }
    End(f);
  }
  void End(int64_t f) {
    if (current == 0) return;
    ++runs.runs;
    if (current > runs.max_frames) runs.max_frames = current, runs.max_first = f - current;
    current = 0;
  }
};

bool IsLabeled(const Eigen::Vector3d& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

// The index of `name` in `names`, or -1.
int IndexOf(const std::vector<std::string>& names, const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

// Whether some point of `frame` (its measured labels and unlabeled points)
// lies within `gate_m` of `position`. A label the labeler only predicted is
// no point.
bool HasPointNear(const LabelsData& labels, int64_t frame, const Eigen::Vector3d& position,
                  double gate_m) {
  const double gate_squared = gate_m * gate_m;
  for (int m = 0; m < labels.num_markers(); ++m) {
    const uint8_t flags = labels.flags[labels.Slot(frame, m)];
    if ((flags & kLabelPredicted) && !(flags & kLabelMeasured)) continue;
    const Eigen::Vector3d label = labels.Position(frame, m);
    if (IsLabeled(label) && (label - position).squaredNorm() <= gate_squared) return true;
  }
  const IndexRange unlabeled = labels.Unlabeled(frame);
  for (int64_t i = unlabeled.begin; i < unlabeled.end; ++i) {
    if ((labels.unlabeled_position[i] - position).squaredNorm() <= gate_squared) return true;
  }
  return false;
}

}  // namespace

LabelScore ScoreLabels(const LabelsData& labels, const TruthData& truth, double gate_m) {
  MC_CHECK(gate_m > 0) << "gate_m " << gate_m;
  const int64_t frames = labels.num_frames;
  RequireSameFrames(truth, frames);
  RequireTruthPart(!truth.marker_position.empty(), "/truth/marker_position",
                   "marker positions, which labels are scored against");
  const int markers = truth.num_markers();
  // The file's marker for each truth marker, by name (-1: absent).
  std::vector<int> file_marker(markers, -1);
  for (int l = 0; l < labels.num_markers(); ++l) {
    const int t = IndexOf(truth.marker_names, labels.marker_names[l]);
    if (t < 0) {
      throw InputError("", "/marker_names",
                       "marker '" + labels.marker_names[l] + "' is not among the truth's markers",
                       "score labels of the same subject and marker set as the truth");
    }
    file_marker[t] = l;
  }
  const std::vector<uint8_t> reconstructable = ReconstructableMarkers(truth);

  LabelScore score;
  score.frames = frames;
  score.markers = markers;
  for (int m = 0; m < markers; ++m) score.absent_markers += file_marker[m] < 0;
  ErrorStats errors;
  // Per marker and link (of the model in the file, when it parses: the
  // diagnostics are left out otherwise).
  std::vector<RunCounter> marker_counter(markers);
  for (int m = 0; m < markers; ++m) marker_counter[m].runs.name = truth.marker_names[m];
  std::vector<int> link_of(markers, -1);
  std::vector<RunCounter> link_counter;
  if (!labels.trial.model_yaml.empty()) {
    try {
      const Model model = ParseModelYaml(labels.trial.model_yaml, "/model");
      link_counter.resize(model.num_links());
      for (int l = 0; l < model.num_links(); ++l) link_counter[l].runs.name = model.link(l).name;
      for (int m = 0; m < markers; ++m) {
        const int k = model.FindMarker(truth.marker_names[m]);
        if (k >= 0) link_of[m] = model.marker(k).link;
      }
    } catch (const InputError&) {
      link_counter.clear();
      std::fill(link_of.begin(), link_of.end(), -1);
    }
  }
  std::vector<uint8_t> link_wrong(link_counter.size(), 0);
  std::vector<int64_t> run(markers, 0);  // current run of wrong frames per marker
  int64_t run_frames_total = 0;
  auto end_run = [&](int m) {
    if (run[m] == 0) return;
    ++score.swaps;
    run_frames_total += run[m];
    if (run[m] > score.swap_max_frames) score.swap_max_frames = run[m];
    run[m] = 0;
  };
  for (int64_t f = 0; f < frames; ++f) {
    std::fill(link_wrong.begin(), link_wrong.end(), 0);
    for (int m = 0; m < markers; ++m) {
      const size_t slot = static_cast<size_t>(f) * markers + m;
      const Eigen::Vector3d true_position(truth.marker_position[3 * slot],
                                          truth.marker_position[3 * slot + 1],
                                          truth.marker_position[3 * slot + 2]);
      Eigen::Vector3d label = Eigen::Vector3d::Constant(kEvalNaN);
      if (file_marker[m] >= 0) label = labels.Position(f, file_marker[m]);
      const bool labeled = IsLabeled(label);
      const double error = labeled ? (label - true_position).norm() : kEvalNaN;
      const bool near = labeled && error <= gate_m;  // false when the truth is NaN
      bool wrong = false;
      if (reconstructable[slot]) {
        ++score.marker_frames;
        const bool with_point = HasPointNear(labels, f, true_position, gate_m);
        score.marker_frames_with_point += with_point;
        score.correct_with_point += with_point && near;
        if (!labeled) {
          ++score.unlabeled;
        } else if (near) {
          ++score.correct;
          errors.Add(error);
        } else {
          ++score.wrong;
          wrong = true;
        }
      } else if (labeled && !near) {
        ++score.wrong_unseen;
      }
      if (wrong) {
        ++run[m];
      } else {
        end_run(m);
      }
      marker_counter[m].Frame(f, wrong);
      if (wrong && link_of[m] >= 0) link_wrong[link_of[m]] = 1;
    }
    for (size_t l = 0; l < link_counter.size(); ++l) link_counter[l].Frame(f, link_wrong[l] != 0);
  }
  for (int m = 0; m < markers; ++m) end_run(m);
  for (RunCounter& c : marker_counter) {
    c.End(frames);
    if (c.runs.frames > 0) score.marker_runs.push_back(c.runs);
  }
  for (RunCounter& c : link_counter) {
    c.End(frames);
    if (c.runs.frames > 0) score.link_runs.push_back(c.runs);
  }
  score.swap_mean_frames =
      Ratio(static_cast<double>(run_frames_total), static_cast<double>(score.swaps));
  score.correct_rate =
      Ratio(static_cast<double>(score.correct), static_cast<double>(score.marker_frames));
  score.correct_rate_with_point = Ratio(static_cast<double>(score.correct_with_point),
                                        static_cast<double>(score.marker_frames_with_point));
  score.rms_mm = 1e3 * errors.Rms();
  score.max_mm = 1e3 * errors.Max();
  return score;
}

LabelAgreement CompareLabels(const LabelsData& a, const LabelsData& b, double gate_m,
                             const std::string& a_name, const std::string& b_name) {
  MC_CHECK(gate_m > 0) << "gate_m " << gate_m;
  if (a.num_frames != b.num_frames) {
    throw InputError(b_name, "/frame_index",
                     "has " + std::to_string(b.num_frames) + " frames but " + a_name + " has " +
                         std::to_string(a.num_frames),
                     "compare labels files of the same frames");
  }
  const bool both_indexed = a.trial.frame_index.size() == static_cast<size_t>(a.num_frames) &&
                            b.trial.frame_index.size() == static_cast<size_t>(b.num_frames);
  if (both_indexed && a.trial.frame_index != b.trial.frame_index) {
    size_t i = 0;
    while (i < a.trial.frame_index.size() && a.trial.frame_index[i] == b.trial.frame_index[i]) ++i;
    throw InputError(b_name, "/frame_index[" + std::to_string(i) + "]",
                     "is " + std::to_string(b.trial.frame_index[i]) + " but " + a_name +
                         " has frame " + std::to_string(a.trial.frame_index[i]) + " there",
                     "compare labels files of the same frames");
  }
  std::vector<int> b_marker(a.num_markers(), -1);
  for (int m = 0; m < a.num_markers(); ++m) {
    b_marker[m] = IndexOf(b.marker_names, a.marker_names[m]);
    if (b_marker[m] < 0) {
      throw InputError(b_name, "/marker_names",
                       "has no marker '" + a.marker_names[m] + "', which " + a_name + " labels",
                       "compare labels files of the same marker set");
    }
  }
  for (const std::string& name : b.marker_names) {
    if (IndexOf(a.marker_names, name) < 0) {
      throw InputError(a_name, "/marker_names",
                       "has no marker '" + name + "', which " + b_name + " labels",
                       "compare labels files of the same marker set");
    }
  }

  LabelAgreement result;
  result.frames = a.num_frames;
  result.markers = a.num_markers();
  ErrorStats distances;
  for (int64_t f = 0; f < a.num_frames; ++f) {
    for (int m = 0; m < a.num_markers(); ++m) {
      const Eigen::Vector3d pa = a.Position(f, m);
      const Eigen::Vector3d pb = b.Position(f, b_marker[m]);
      const bool in_a = IsLabeled(pa), in_b = IsLabeled(pb);
      if (!in_a && !in_b) continue;
      ++result.marker_frames;
      if (in_a && !in_b) {
        ++result.only_a;
      } else if (!in_a) {
        ++result.only_b;
      } else {
        const double distance = (pa - pb).norm();
        if (distance <= gate_m) {
          ++result.agree;
          distances.Add(distance);
        } else {
          ++result.differ;
        }
      }
    }
  }
  result.agree_rate =
      Ratio(static_cast<double>(result.agree), static_cast<double>(result.marker_frames));
  result.rms_mm = 1e3 * distances.Rms();
  result.max_mm = 1e3 * distances.Max();
  return result;
}

}  // namespace mc
