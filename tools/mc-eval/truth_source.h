#pragma once

// Where mc-eval finds the ground truth of a stage file.

#include <cstdint>
#include <string>
#include <vector>

#include "formats/stage/truth.h"

namespace mc {

struct TruthSource {
  TruthData truth;   // cut to the frames of the scored file (SelectTruthFrames)
  std::string path;  // the file that holds it
  // How it was found: "--truth", "the file itself", or "provenance".
  std::string how;
  // The files visited, the scored file first.
  std::vector<std::string> visited;
};

// Finds the truth of the stage file `output_path`:
//   1. `truth_path` when not empty (an explicit --truth wins over everything);
//   2. else the group /truth of the file itself (what mc-synth writes);
//   3. else the files named by the root attribute `inputs` (provenance),
//      breadth first through the chain of inputs, until a stage file with
//      /truth is found. Relative input paths are tried against the directory
//      of the file that names them, then against the working directory; inputs
//      that are not stage files (calibration YAML, ...) are passed over.
// The truth is then cut to the scored file's frames by frame_index. A truth
// from another file loses centroid_marker and point_marker (they describe
// that file's centroids and points, not these).
//
// Throws InputError naming `output_path` and the attribute `inputs` (with the
// files followed) when no truth is found, or naming `truth_path` when it has
// no /truth; and when the truth lacks a frame of the scored file.
TruthSource FindTruth(const std::string& output_path, const std::string& truth_path = "");

// The truth restricted to the frames `wanted_frame_index` (frame numbers of
// the scored file), given `truth_frame_index`, the frame numbers of the
// truth's file. Throws InputError naming `truth_name` for a frame the truth
// lacks.
TruthData SelectTruthFrames(const TruthData& truth, const std::vector<int64_t>& truth_frame_index,
                            const std::vector<int64_t>& wanted_frame_index,
                            const std::string& truth_name);

}  // namespace mc
