#pragma once

// Virtual-studio trials for the mc-label tests: mc-synth writes a points file
// with its truth, mc-label runs on a copy without the truth (CopyWithoutTruth:
// no processing stage may read it), mc-eval's ScoreLabels scores the result.

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/truth.h"
#include "tests/support/test_support.h"
#include "tools/mc-eval/score_labels.h"
#include "tools/mc-label/run_label.h"
#include "tools/mc-synth/synth.h"

namespace mc::test {

inline constexpr double kScoreGateM = 0.015;  // mc-eval's default gate

inline std::string ModelPath(const std::string& name) {
  return (SourceDir() / "models" / (name + ".yaml")).string();
}

struct TrialSpec {
  std::string model = "human41";  // a name in models/ or a BVH path
  std::string markers;            // a marker set path; empty: the model's
  std::string motion = "mix";
  double duration_s = 4.0;
  double ghost_points = 0.03;
  double centroid_noise_px = 0.05;
  bool occlusion = true;
  uint64_t seed = 1;
};

// Synthesizes `spec` to dir/name.m3d.h5 (with truth) and dir/name.input.m3d.h5 (without).
inline void SynthesizePoints(const TrialSpec& spec, const TempDir& dir, const std::string& name) {
  SynthOptions synth;
  synth.model = spec.model;
  synth.markers = spec.markers;
  ParseMotionKind(spec.motion, &synth.motion);
  synth.duration_s = spec.duration_s;
  // The placement these trials were measured with (a clip's mean root at the
  // centre), so that the labeling figures stay comparable across versions.
  synth.placement = Placement::kMean;
  synth.studio.ghost_point_rate = spec.ghost_points;
  synth.studio.centroid_noise_px = spec.centroid_noise_px;
  synth.studio.body_occlusion = spec.occlusion;
  synth.studio.seed = spec.seed;
  synth.points_path = dir.File(name + ".m3d.h5");
  synth.threads = 2;
  RunSynth(synth);
  CopyWithoutTruth(synth.points_path, dir.File(name + ".input.m3d.h5"));
}

// Rewrites the points file `path` (with truth) keeping frames [first, T) and
// only the points for which keep(frame, marker) is true (marker -1: a ghost),
// so that a test can start mid-motion or hide a limb. Writes `path` again
// and its truth-free copy `input_path`.
inline void EditTrial(const std::string& path, const std::string& input_path, int64_t first,
                      const std::function<bool(int64_t, int)>& keep) {
  const PointsData in = ReadPointsFile(path);
  const TruthData truth_in = *ReadTruth(path);
  const int M = truth_in.num_markers(), C = truth_in.num_cameras();
  const int D = truth_in.num_coordinates();
  const int64_t T = in.num_frames();
  PointsData out;
  out.trial = in.trial;
  out.trial.frame_index.assign(in.trial.frame_index.begin() + first, in.trial.frame_index.end());
  out.camera_ids = in.camera_ids;
  out.offsets = {0};
  out.ray_offsets = {0};
  TruthData truth;
  truth.marker_names = truth_in.marker_names;
  truth.coordinate_names = truth_in.coordinate_names;
  truth.camera_ids = truth_in.camera_ids;
  truth.num_frames = static_cast<int>(T - first);
  truth.marker_position.assign(truth_in.marker_position.begin() + first * M * 3,
                               truth_in.marker_position.end());
  truth.q.assign(truth_in.q.begin() + first * D, truth_in.q.end());
  truth.projection_offsets = {0};
  for (int64_t t = first; t < T; ++t) {
    const IndexRange points = in.Points(t);
    for (int64_t p = points.begin; p < points.end; ++p) {
      const int marker = truth_in.point_marker[p];
      if (!keep(t - first, marker)) continue;
      out.position.push_back(in.position[p]);
      out.residual_px.push_back(in.residual_px[p]);
      out.ray_distance_m.push_back(in.ray_distance_m[p]);
      const IndexRange rays = in.Rays(p);
      for (int64_t r = rays.begin; r < rays.end; ++r) {
        out.ray_camera.push_back(in.ray_camera[r]);
        out.ray_centroid.push_back(in.ray_centroid[r]);
      }
      out.ray_offsets.push_back(static_cast<int64_t>(out.ray_camera.size()));
      truth.point_marker.push_back(marker);
    }
    out.offsets.push_back(out.num_points());
    for (int c = 0; c < C; ++c) {
      const IndexRange proj = truth_in.Projections(t, c);
      for (int64_t i = proj.begin; i < proj.end; ++i) {
        const int marker = truth_in.projection_marker[i];
        truth.projection_marker.push_back(marker);
        truth.projection_x.push_back(truth_in.projection_x[i]);
        truth.projection_y.push_back(truth_in.projection_y[i]);
        // A removed point's marker was not reconstructable.
        truth.projection_visible.push_back(keep(t - first, marker) ? truth_in.projection_visible[i]
                                                                   : 0);
      }
      truth.projection_offsets.push_back(static_cast<int64_t>(truth.projection_marker.size()));
    }
  }
  Provenance provenance = ReadProvenance(path);
  WritePointsFile(path, out, provenance, &truth);
  CopyWithoutTruth(path, input_path);
}

// A trial dir/name of a BVH clip driving its own skeleton with the CMU BVH
// marker set models/cmu_bvh.markers<markers>.yaml; returns the path of the
// skeleton's model (written from the points file's /model).
inline std::string SynthesizeOnBvhSkeleton(const TempDir& dir, const std::string& name,
                                           const std::string& bvh_path, int markers,
                                           double seconds) {
  TrialSpec spec;
  spec.model = bvh_path;
  spec.markers =
      (SourceDir() / "models" / ("cmu_bvh.markers" + std::to_string(markers) + ".yaml")).string();
  spec.duration_s = seconds;
  SynthesizePoints(spec, dir, name);
  const std::string model_path = dir.File(name + ".model.yaml");
  WriteTextFile(model_path, ReadPointsFile(dir.File(name + ".input.m3d.h5")).trial.model_yaml);
  return model_path;
}

// The hidden-arm trial: a 4 s human41 trial dir/name whose left arm's 7
// markers are hidden in frames [begin, end) (1 s at 30 Hz by default).
// Returns which of `model`'s markers are the arm's.
inline std::vector<char> SynthesizeHiddenLeftArm(const TempDir& dir, const std::string& name,
                                                 const Model& model, int64_t begin = 40,
                                                 int64_t end = 70) {
  TrialSpec spec;
  spec.duration_s = 4;
  SynthesizePoints(spec, dir, name);
  std::vector<char> arm(model.num_markers(), 0);
  for (const char* marker : {"LSHO", "LUPA", "LELB", "LFRM", "LWRA", "LWRB", "LFIN"}) {
    const int m = model.FindMarker(marker);
    EXPECT_GE(m, 0) << marker;
    if (m >= 0) arm[m] = 1;
  }
  EditTrial(dir.File(name + ".m3d.h5"), dir.File(name + ".input.m3d.h5"), 0,
            [&](int64_t t, int marker) {
              return !(t >= begin && t < end && marker >= 0 && arm[marker]);
            });
  return arm;
}

// Of the points of the `chosen` markers in frames [begin, end) (truth
// point_marker), how many carry their own marker's label.
struct ChosenMarkersScore {
  int64_t points = 0, correct = 0;
};
inline ChosenMarkersScore ScoreChosenMarkers(const LabelsData& labels, const PointsData& points,
                                             const TruthData& truth,
                                             const std::vector<char>& chosen, int64_t begin,
                                             int64_t end) {
  ChosenMarkersScore score;
  for (int64_t t = begin; t < end; ++t) {
    const IndexRange range = points.Points(t);
    for (int64_t p = range.begin; p < range.end; ++p) {
      const int marker = truth.point_marker[p];
      if (marker < 0 || !chosen[marker]) continue;
      ++score.points;
      score.correct += labels.point_index[labels.Slot(t, marker)] == p - range.begin;
    }
  }
  return score;
}

// Labels pointing at ghost points (truth point_marker -1).
inline int64_t LabelsOnGhosts(const LabelsData& labels, const std::string& points_path) {
  const PointsData points = ReadPointsFile(points_path);
  const TruthData truth = *ReadTruth(points_path);
  int64_t count = 0;
  for (int t = 0; t < labels.num_frames; ++t) {
    for (int m = 0; m < labels.num_markers(); ++m) {
      const int32_t p = labels.point_index[labels.Slot(t, m)];
      if (p >= 0 && truth.point_marker[points.Points(t).begin + p] == kTruthGhost) ++count;
    }
  }
  return count;
}

struct LabeledTrial {
  LabelSummary summary;
  LabelsData labels;
  LabelScore score;
};

// Labels dir/name.input.m3d.h5 with `model_yaml` (+ `markers`) and scores it
// against the truth of dir/name.m3d.h5.
inline LabeledTrial LabelAndScore(const TempDir& dir, const std::string& name,
                                  const std::string& model_yaml, const std::string& markers,
                                  LabelOptions options = LabelOptions()) {
  options.input_path = dir.File(name + ".input.m3d.h5");
  options.model_path = model_yaml;
  options.markers_path = markers;
  options.output_path = dir.File(name + ".labels.h5");
  options.threads = 2;
  options.command_line = "mc-label " + options.input_path;
  LabeledTrial trial;
  trial.summary = RunLabel(options);
  trial.labels = ReadLabelsFile(options.output_path);
  const TruthData truth = *ReadTruth(dir.File(name + ".m3d.h5"));
  trial.score = ScoreLabels(trial.labels, truth, kScoreGateM);
  return trial;
}

inline std::string Describe(const LabelScore& s) {
  return "correct " + std::to_string(s.correct) + " / " + std::to_string(s.marker_frames) +
         " (wrong " + std::to_string(s.wrong) + ", unlabeled " + std::to_string(s.unlabeled) +
         "), swaps " + std::to_string(s.swaps) + " runs, longest " +
         std::to_string(s.swap_max_frames) + " frames";
}

}  // namespace mc::test
