#pragma once

// The frames a subject calibration fits: the trials' markers in the model's
// order, a first pose per frame by marker IK, and the choice of frames that
// cover the subject's range of motion.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"

namespace mc {

// One trial's marker positions in the model's marker order.
struct TrialMarkers {
  std::string path;
  int num_frames = 0;
  int num_markers = 0;  // the model's
  // num_frames * num_markers rows of x y z (m); NaN where unseen or absent.
  MarkerPositions positions;
  std::vector<std::string> absent_markers;   // model markers the file lacks
  std::vector<std::string> ignored_markers;  // file markers the model lacks

  // The rows of frame t (num_markers x 3).
  auto Frame(int t) const { return positions.middleRows(t * num_markers, num_markers); }
};

// Matches a labels file's markers to the model's by name. Throws InputError
// naming the file when it has fewer than half of the model's markers (with
// weight > 0), listing the ones it lacks.
TrialMarkers MatchTrialMarkers(const Model& model, const std::vector<std::string>& file_names,
                               const std::vector<double>& file_positions, int num_frames,
                               const std::string& path);

// A frame worth fitting: where it is and its first pose.
struct FrameCandidate {
  int trial = 0;
  int frame = 0;  // row in the trial
  int num_markers = 0;
  double rms_residual_m = 0;  // of the IK fit that gave q
  Eigen::VectorXd q;
};

struct FramePoseOptions {
  // A frame needs at least this fraction of the model's (weighted) markers.
  double min_marker_fraction = 0.7;
  // Only these rows of each trial, as ParseFrameRanges reads them (empty:
  // all).
  std::string frame_ranges;
};

// Marker IK through every usable frame of every trial, warm-started frame to
// frame (the first frame, and any whose fit jumps, from the default pose
// rigidly placed on the pelvis markers). Frames with too few markers are
// skipped; the rest are returned in trial and frame order.
// seeds (optional): poses known for some frames (the joint fit's); at such a
// frame the fit also starts from the seed, and the better fit is kept, so
// that a warm start settled in a wrong minimum (an arm turned) is left there.
std::vector<FrameCandidate> SolveFramePoses(const Model& model,
                                            const std::vector<TrialMarkers>& trials,
                                            const FramePoseOptions& options, int threads,
                                            const std::vector<FrameCandidate>* seeds = nullptr);

// The default pose with its root moved rigidly (Kabsch) onto the markers of
// the root and its child links; the default pose itself when fewer than 3 of
// them are present.
Eigen::VectorXd PlaceDefaultPose(const Model& model,
                                 const Eigen::Ref<const MarkerPositions>& targets);

// Greedy farthest-point sampling in joint space for coverage: start from the
// frame with the lowest residual, then repeatedly add the frame whose pose is
// farthest (RMS over non-root coordinates of Difference, rad or m) from every
// frame chosen so far, until max_frames. Frames whose residual exceeds
// max_residual_ratio x the median are left out first (bad frames). Returns
// indices into `candidates`, ascending.
std::vector<int> SelectCoverageFrames(const Model& model,
                                      const std::vector<FrameCandidate>& candidates, int max_frames,
                                      double max_residual_ratio);

// Marker positions labeled wrong in a trial (the file's own labels: in
// nick_freeform's last 126 frames RTOE sits 0.7-1.4 m from RANK, the other
// foot markers unseen): a position whose distance to most of its neighbours
// seen in the frame (at least two; the markers on its own link and on the
// links one joint away) is over twice that pair's median distance over the
// trial and over it by more than min_excess_m. Joint motion and skin slide
// stay within that (a thigh and an ankle marker: 0.15-0.55 m about a median
// of 0.45); a point far off does not. Sets them NaN; returns the count per
// marker.
std::vector<int64_t> DropStrayPositions(const Model& model, double min_excess_m,
                                        TrialMarkers* trial);

// Parses "A:B[,C:D,...]" (rows A to B-1; "A" alone: one row; "A:" to the
// end) against num_frames. Throws UsageError for malformed text.
std::vector<int> ParseFrameRanges(const std::string& text, int num_frames);

}  // namespace mc
