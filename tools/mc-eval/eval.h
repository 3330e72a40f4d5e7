#pragma once

// mc-eval: scores a stage file against the ground truth it came from, or one
// labels file against another.

#include <string>
#include <variant>

#include "tools/mc-eval/score_centroids.h"
#include "tools/mc-eval/score_labels.h"
#include "tools/mc-eval/score_points.h"
#include "tools/mc-eval/score_pose.h"

namespace mc {

struct EvalOptions {
  std::string output_path;   // the stage file to score
  std::string truth_path;    // optional; wins over /truth and provenance (see FindTruth)
  std::string against_path;  // optional: compare two labels files instead of scoring
  double gate_px = 2.0;      // centroid-to-projection gate
  double gate_mm = 15.0;     // point/label-to-marker gate (and label agreement)

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

// What was scored against what, and the score of its kind.
struct EvalSummary {
  // "centroids", "points", "labels", "pose", or "labels_agreement" (--against).
  std::string kind;
  std::string output_path;
  std::string reference_path;  // the truth's file, or the --against file
  std::string reference_how;   // "--truth", "the file itself", "provenance", "--against"
  double gate = 0;             // in the unit of `gate_unit`
  std::string gate_unit;       // "px" or "mm"; empty for pose (no gate)
  std::variant<CentroidScore, PointScore, LabelScore, PoseScore, LabelAgreement> score;

  // A few human lines with units (stdout without --json).
  std::string Report() const;
  // One flat JSON object, one line without a newline: "kind", "file",
  // "truth" (or "against"), "gate_px"/"gate_mm", then the score's members
  // (report.h).
  std::string Json() const;
};

// Reads the file (and its truth, or the --against file), dispatches on the
// file kind and scores it. Throws InputError for a file kind mc-eval cannot
// score (a frames file, or a non-labels file with --against), a missing
// truth, and data that do not fit together (naming the file).
EvalSummary RunEval(const EvalOptions& options);

}  // namespace mc
