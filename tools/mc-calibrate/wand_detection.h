#pragma once

// Finding the wand in each camera's 2D blobs: three blobs on a line, the
// middle one between the others, splitting the gap in (nearly) the wand's
// distance ratio. Perspective changes the ratio a little, never enough to
// swap it for its inverse, so the ratio also says which end is which.
//
// A two-marker wand has no such signature: any two blobs could be it, and its
// ends look alike. Only camera-frames with exactly two blobs (at least
// min_length_px apart) are sightings; frames with more blobs are skipped and
// counted (crowded). Their ends are in no particular order until
// OrderTwoMarkerEnds (initial_poses.h) matches them between cameras.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "formats/calibration/wand_file.h"
#include "formats/stage/centroids_file.h"

namespace mc {

struct WandDetectionOptions {
  // The middle blob may lie this far from the line through the end blobs:
  // max_line_distance_px + max_line_distance_fraction * the wand's length in px.
  double max_line_distance_px = 1.5;
  double max_line_distance_fraction = 0.02;
  // Accepted |log(image ratio / wand ratio)|, as a fraction of |log(wand
  // ratio)| (1 would accept the mirrored wand).
  double ratio_tolerance = 0.6;
  double min_length_px = 15;  // shorter images (wand pointing at the camera) are unreliable
  int max_blobs = 12;         // camera-frames with more blobs are skipped (cost C(n,3))
                              // (two-marker wands: always 2)

  // Throws UsageError naming the field and the rule it breaks.
  void Validate() const;
};

// The wand's markers in one camera-frame, in the wand file's order (two-marker
// wands: the first two, in an order matched between cameras later).
struct WandSighting {
  int64_t frame = 0;  // row of the centroids file
  int camera = 0;
  std::array<Eigen::Vector2d, 3> pixel;
};

struct WandDetectionSummary {
  std::vector<int64_t> sightings_per_camera;
  std::vector<int64_t> ambiguous_per_camera;  // two or more wand-like triples
  std::vector<int64_t> crowded_per_camera;    // more than max_blobs (two-marker: 2) blobs
  int64_t frames_with_two_cameras = 0;        // frames that constrain the geometry
};

// Candidate wands among `blobs`, each as indices (first, middle, last).
std::vector<std::array<int, 3>> FindWandCandidates(std::span<const Eigen::Vector2d> blobs,
                                                   const Wand& wand,
                                                   const WandDetectionOptions& options);

// Every unambiguous sighting in the trial, sorted by frame then camera.
// Camera-frames whose status is not ok are skipped.
std::vector<WandSighting> DetectWand(const CentroidsData& centroids, const Wand& wand,
                                     const WandDetectionOptions& options,
                                     WandDetectionSummary* summary);

}  // namespace mc
