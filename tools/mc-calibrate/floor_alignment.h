#pragma once

// Setting the world frame from a static floor trial: the floor frame's markers
// are found in the calibrated cameras (rays of blobs that meet in at least
// min_cameras cameras, averaged over the trial's frames), matched to the floor
// file's markers by their distances (every assignment is tried; the one with
// the smallest rigid-fit residual wins), and the rigid transform that puts
// them at their positions becomes the calibration's world frame.

#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "formats/calibration/floor_file.h"
#include "formats/stage/centroids_file.h"

namespace mc {

struct FloorAlignmentOptions {
  double max_pixel_distance_px = 2.0;  // a blob supports a point within this
  double max_ray_distance_m = 0.005;   // two rays seed a point when this close
  int min_cameras = 3;
  int max_frames = 30;           // frames used, evenly spread over the trial
  double max_fit_rms_m = 0.005;  // the matched markers' rigid-fit residual
};

struct FloorAlignmentSummary {
  int points_found = 0;  // static points reconstructed
  int markers_matched = 0;
  double fit_rms_mm = 0;
  std::vector<Eigen::Vector3d> marker_in_current;  // per floor marker, before the move
};

// Returns world_from_current. Throws InputError naming the floor trial when
// its markers are not found or do not fit the floor file.
Rigid3d AlignToFloor(const CentroidsData& floor_trial, const std::string& trial_name,
                     const std::vector<Camera>& cameras, const FloorFrame& floor,
                     const FloorAlignmentOptions& options, FloorAlignmentSummary* summary);

}  // namespace mc
