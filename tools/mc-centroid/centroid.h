#pragma once

// mc-centroid: a frames file (or image sequences) -> a centroids file, the 2D
// blobs of every camera in every frame (formats/SPEC.md, "Centroids file";
// tools/mc-centroid/README.md for the method).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "tools/mc-centroid/detector.h"
#include "tools/mc-centroid/source.h"

namespace mc {

struct CentroidOptions {
  // Input: a frames file, or image sequences (one per camera).
  std::string input_path;
  ImageSequenceOptions images;
  std::string output_path;

  // Threshold. Automatic (the default): per camera, background +
  // max(threshold_sigmas · noise SD, min_contrast), estimated from
  // background_frames images spread over the trial. A fixed threshold
  // (DN of the images) replaces it for all cameras; per-camera values win.
  bool auto_threshold = true;
  int threshold = -1;  // >= 0: fixed for every camera
  std::vector<std::pair<std::string, int>> camera_thresholds;
  double threshold_sigmas = 6.0;
  double min_contrast_dn = 10.0;  // in DN of an 8-bit image; scaled by 2^(bit_depth - 8)
  int background_frames = 8;

  DetectorOptions detector;

  // Masks: a mask file, and/or masks learned from empty-volume recordings.
  std::string mask_path;
  std::vector<std::string> learn_mask_paths;
  double learn_mask_fraction = 0.0;  // of the empty frames a pixel must be bright in (0: any)
  int mask_margin_px = 2;            // learned masks grow by this much
  std::string write_mask_path;       // writes the masks in use (mc.masks YAML)

  int threads = 1;
  std::string command_line;  // provenance

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

struct CameraCentroidSummary {
  std::string id;
  int threshold = 0;
  double background = 0;
  double noise_sd = 0;
  bool auto_threshold = false;
  int64_t masked_pixels = 0;
  int64_t centroids = 0;
};

struct CentroidSummary {
  int64_t frames = 0;
  int cameras = 0;
  int64_t camera_frames = 0;  // frames × cameras
  int64_t processed = 0;      // camera-frames whose image was searched
  int64_t missing = 0;        // status missing: no image
  int64_t incomplete = 0;     // status incomplete (lost packets): skipped
  int64_t damaged = 0;        // image could not be decoded: skipped (status incomplete)
  DetectStats detect;
  std::vector<CameraCentroidSummary> per_camera;
  double seconds = 0;
  std::string Report() const;  // a short human summary for stderr
};

// Runs the stage; throws InputError (bad input) or UsageError (bad options).
CentroidSummary RunCentroid(const CentroidOptions& options);

}  // namespace mc
