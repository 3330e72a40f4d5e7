#pragma once

#include <cstdint>

#include "formats/stage/points_file.h"
#include "formats/stage/truth.h"
#include "tools/mc-eval/eval_common.h"

namespace mc {

// How a points file compares with the true marker positions.
//
// Per frame, points are matched to the markers whose true position is known,
// one to one and greedily by distance within the gate (GreedyMatch). A marker
// is reconstructable in a frame when at least 2 cameras saw it
// (ReconstructableMarkers); a reconstructable marker without a point is
// missed. A point matched to no marker is a ghost. A point that sits on a
// marker that was not reconstructable still counts as matched (not a ghost).
struct PointScore {
  int64_t frames = 0;
  int64_t points = 0;
  int64_t matched = 0;            // points matched to a marker
  int64_t ghosts = 0;             // points matched to no marker
  int64_t reconstructable = 0;    // reconstructable marker-frames
  int64_t missed = 0;             // of those, without a point
  double rms_mm = kEvalNaN;       // RMS 3D error of the matched points
  double max_mm = kEvalNaN;       // largest 3D error of a matched point
  double missed_rate = kEvalNaN;  // missed / reconstructable
  double ghost_rate = kEvalNaN;   // ghosts / points
};

// Scores `points` against `truth` (same frames, with marker positions).
// Throws InputError (without a file name; the caller adds it) when they do
// not fit together. gate_m > 0.
PointScore ScorePoints(const PointsData& points, const TruthData& truth, double gate_m);

}  // namespace mc
