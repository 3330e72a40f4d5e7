#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/stage/labels_file.h"
#include "formats/stage/truth.h"
#include "tools/mc-eval/eval_common.h"

namespace mc {

// How a labels file compares with the true marker positions.
//
// Scored are the marker-frames in which the marker is reconstructable
// (ReconstructableMarkers: at least 2 cameras saw it). Each is
//   correct    labeled within the gate of that marker's true position,
//   wrong      labeled farther away (on another marker, a ghost, or nowhere
//              near),
//   unlabeled  the label is NaN (or the file lacks the marker).
// Markers are matched by name; the file may list them in any order.
//
// A reconstructable marker-frame also counts "with a point" when one of the
// frame's points (its measured labels and its unlabeled points) lies within
// the gate of the true position. A marker seen by 2+ cameras whose blobs
// merged with another marker's has none, and no labeler can label it;
// correct_rate_with_point leaves such marker-frames out.
//
// Swaps: a swap run is a maximal run of consecutive frames (consecutive rows
// of the file) in which one marker is wrong. Runs are counted per marker, so
// two markers whose labels are exchanged for 5 frames give 2 runs of length 5.
// A frame where the marker is not wrong (correct, unlabeled or not
// reconstructable) ends the run.
//
// Per marker and per link ("cluster": the markers of one link of the model
// copied into the labels file), for diagnosis: a link's run is a maximal run
// of frames in which any of its markers is wrong (a turned foot shows as one
// long run of its link, its markers' runs interleaved).
struct WrongRuns {
  std::string name;        // the marker's, or the link's
  int64_t frames = 0;      // wrong frames
  int64_t runs = 0;        // runs
  int64_t max_frames = 0;  // the longest run
  int64_t max_first = -1;  // its first frame (file row)
};

struct LabelScore {
  int64_t frames = 0;
  int markers = 0;
  int absent_markers = 0;     // truth markers the file does not name
  int64_t marker_frames = 0;  // reconstructable marker-frames (the denominator)
  int64_t correct = 0;
  int64_t wrong = 0;
  int64_t unlabeled = 0;
  // Labels of markers in frames where they were not reconstructable and that
  // lie farther than the gate from the true position (not part of `wrong`).
  int64_t wrong_unseen = 0;
  int64_t swaps = 0;                          // swap runs
  int64_t swap_max_frames = 0;                // longest run (0 without runs)
  double swap_mean_frames = kEvalNaN;         // mean run length
  double correct_rate = kEvalNaN;             // correct / marker_frames
  int64_t marker_frames_with_point = 0;       // of marker_frames, a point within the gate
  int64_t correct_with_point = 0;             // of those, labeled correctly
  double correct_rate_with_point = kEvalNaN;  // correct_with_point / marker_frames_with_point
  double rms_mm = kEvalNaN;                   // RMS error of the correct labels
  double max_mm = kEvalNaN;                   // largest error of a correct label
  // Markers (truth order) and links (model order) with a wrong frame; links
  // only when the file carries its model.
  std::vector<WrongRuns> marker_runs, link_runs;
};

// Scores `labels` against `truth` (same frames, with marker positions).
// Throws InputError (without a file name; the caller adds it) when they do not
// fit together, e.g. a marker of the file is not in the truth. gate_m > 0.
LabelScore ScoreLabels(const LabelsData& labels, const TruthData& truth, double gate_m);

// How two labels files of the same trial agree (e.g. a relabeled C3D against
// the original). Markers are matched by name and must be the same set; the
// frames must be the same (count and frame_index).
//
// A marker-frame counts when at least one file labels it; it agrees when both
// label it within the gate of each other. Marker-frames labeled in neither
// file are not counted.
struct LabelAgreement {
  int64_t frames = 0;
  int markers = 0;
  int64_t marker_frames = 0;     // labeled in at least one file
  int64_t agree = 0;             // both labeled, within the gate
  int64_t differ = 0;            // both labeled, farther apart
  int64_t only_a = 0;            // labeled in A only
  int64_t only_b = 0;            // labeled in B only
  double agree_rate = kEvalNaN;  // agree / marker_frames
  double rms_mm = kEvalNaN;      // RMS distance of the agreeing labels
  double max_mm = kEvalNaN;
};

// Throws InputError naming file `b_name` or `a_name` when the marker sets or
// frames differ. gate_m > 0.
LabelAgreement CompareLabels(const LabelsData& a, const LabelsData& b, double gate_m,
                             const std::string& a_name = "A", const std::string& b_name = "B");

}  // namespace mc
