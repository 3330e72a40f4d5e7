#pragma once

// First estimate of every camera's pose from wand sightings, before the bundle
// adjustment: the essential matrix of the best-connected camera pair (OpenCV,
// RANSAC on the undistorted wand markers) gives their relative pose, scaled so
// that the triangulated wand has its known length; every other camera is then
// added by PnP (RANSAC) on wand markers triangulated from the cameras already
// placed, most-connected first. The world frame is the first camera's.
//
// Two-marker wands: their ends are not matched between cameras yet, so the
// essential matrix and PnP use the midpoint of the two blobs (within ~1.5 px
// of the wand centre's projection for a 0.5 m wand at 4 m); the pair's ends
// are matched by the epipolar constraint for the scale; once every camera is
// placed, OrderTwoMarkerEnds matches the ends in every frame.

#include <vector>

#include "core/geometry/camera.h"
#include "formats/calibration/wand_file.h"
#include "tools/mc-calibrate/wand_detection.h"

namespace mc {

struct InitialPosesOptions {
  int min_shared_frames = 10;        // wand frames a camera must share with placed cameras
  double ransac_threshold_px = 4.0;  // loose: the initial intrinsics may be a few % off
  // A wave whose markers spread less than this fraction of their largest SD
  // along their smallest principal axis is planar: the cameras are not
  // determined.
  double min_planarity_ratio = 0.05;
};

struct InitialPosesSummary {
  int reference_camera = -1;  // the world frame
  int paired_camera = -1;
  std::vector<int> order;        // cameras in the order they were placed
  double wand_spread_ratio = 0;  // smallest / largest principal SD of the wand markers
};

struct EndOrderingOptions {
  // A two-marker sighting is kept when the wrong match of its ends
  // reprojects worse than min_ratio x the right one + min_margin_px;
  // otherwise (the wand along an epipolar line) it is dropped.
  double min_ratio = 3.0;
  double min_margin_px = 5.0;
};

// `cameras` hold the initial intrinsics; their poses are set. Throws
// InputError (naming `trial_name` and the cameras) when a camera cannot be
// connected or the wave is degenerate.
void EstimateInitialPoses(const Wand& wand, const std::vector<WandSighting>& sightings,
                          const InitialPosesOptions& options, const std::string& trial_name,
                          std::vector<Camera>* cameras, InitialPosesSummary* summary);

// Triangulates the first `marker_count` wand markers of one frame from its
// sightings in cameras whose `placed` flag is set; false with fewer than two.
bool TriangulateWandFrame(const std::vector<Camera>& cameras, const std::vector<uint8_t>& placed,
                          const WandSighting* first, const WandSighting* end, int marker_count,
                          std::array<Eigen::Vector3d, 3>* markers);

// Two-marker wands, every camera placed: in each frame, the sighting of the
// camera earliest in `order` fixes which end is end 0; every other sighting
// gets the match of its two blobs that reprojects best with the sightings
// already matched (swapping its pixels where needed). Ambiguous sightings are
// removed; returns how many, per camera.
std::vector<int64_t> OrderTwoMarkerEnds(const std::vector<Camera>& cameras,
                                        const std::vector<int>& order,
                                        const EndOrderingOptions& options,
                                        std::vector<WandSighting>* sightings);

// Smallest / largest principal SD of a point cloud (0 for fewer than 4 points).
double SpreadRatio(const std::vector<Eigen::Vector3d>& points);

}  // namespace mc
