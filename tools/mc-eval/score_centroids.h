#pragma once

#include <cstdint>

#include "formats/stage/centroids_file.h"
#include "formats/stage/truth.h"
#include "tools/mc-eval/eval_common.h"

namespace mc {

// How a centroids file compares with the true projections of the markers.
//
// In every camera-frame whose status is not kMissing, each visible true
// projection is matched to a centroid of the same camera-frame within the
// gate, one to one and greedily by distance (GreedyMatch). Errors are
// centroid − truth in pixels.
struct CentroidScore {
  int64_t frames = 0;
  int cameras = 0;
  int64_t camera_frames = 0;          // scored: status not missing
  int64_t missing_camera_frames = 0;  // skipped
  int64_t visible = 0;                // visible true projections in scored camera-frames
  int64_t matched = 0;                // of those, matched to a centroid
  int64_t centroids = 0;              // centroids in scored camera-frames
  int64_t false_blobs = 0;            // centroids matched to no visible projection
  double rms_px = kEvalNaN;           // RMS of the 2D error length
  double max_px = kEvalNaN;           // largest 2D error length
  double rms_x_px = kEvalNaN;         // RMS of the error along x (compare: noise SD per axis)
  double rms_y_px = kEvalNaN;         // RMS of the error along y
  double bias_x_px = kEvalNaN;        // mean error along x
  double bias_y_px = kEvalNaN;        // mean error along y
  double detection_rate = kEvalNaN;   // matched / visible
  double false_blob_rate = kEvalNaN;  // false_blobs / camera_frames
};

// Scores `centroids` against `truth` (which must cover the same frames and
// hold projections for every camera of the file, matched by camera id).
// Throws InputError (without a file name; the caller adds it) when they do
// not fit together. gate_px > 0.
CentroidScore ScoreCentroids(const CentroidsData& centroids, const TruthData& truth,
                             double gate_px);

}  // namespace mc
