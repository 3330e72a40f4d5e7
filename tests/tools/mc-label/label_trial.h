#pragma once

// Virtual-studio trials for the mc-label tests: mc-synth writes a points file
// with its truth, mc-label runs on a copy without the truth (CopyWithoutTruth:
// no processing stage may read it), mc-eval's ScoreLabels scores the result.

#include <gtest/gtest.h>

#include <string>

#include "formats/stage/labels_file.h"
#include "formats/stage/truth.h"
#include "tests/support/test_support.h"
#include "tools/mc-eval/score_labels.h"
#include "tools/mc-label/label.h"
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
  synth.studio.ghost_point_rate = spec.ghost_points;
  synth.studio.centroid_noise_px = spec.centroid_noise_px;
  synth.studio.body_occlusion = spec.occlusion;
  synth.studio.seed = spec.seed;
  synth.points_path = dir.File(name + ".m3d.h5");
  synth.threads = 2;
  RunSynth(synth);
  CopyWithoutTruth(synth.points_path, dir.File(name + ".input.m3d.h5"));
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
