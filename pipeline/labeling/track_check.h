#pragma once

// The track check: after the passes (forward, backward, rewind), every
// label is checked again against the points' own tracks through time, a
// cue the tracker does not use (it predicts poses, not points). The points
// are linked frame to frame into tracks where the link is unambiguous
// (constant velocity, a gate, the nearest candidate much nearer than the
// second, both ways, among the points and tracks not linked yet in the
// frame: links are made in rounds until none is left to make; a track may
// bridge a short gap), and each track votes
// for the marker that holds most of its frames. Where a strong majority
// exists:
//   - frames of the track left unlabeled get the majority's marker (a
//     marker dropped by the outlier test while its point is there: a
//     skin marker that drifts from its rigid place, a wrist marker the
//     hand's flexion moves; found in camargo_ccw_fast's R_PSIS and
//     btk_shoulder's RWRA, unlabeled 20-64 frames);
//   - a short run labeled with another marker is relabeled (a pair
//     exchanged for a few frames: the wrist's radius and ulna markers; an
//     arm back from hiding with the elbow's point under the wrist's label
//     until the tracker finds its error); the marker that held the point
//     loses it unless its own track gives it another.
// A marker two tracks want (the one of the point it holds and another, or
// two that would give it a point) is first judged by the rigid geometry of
// its link over a window of frames: each candidate track's points are
// compared, frame by frame, with the distances from the marker to its
// link's other labeled markers that the calibrated model gives; a track
// whose points keep those distances clearly better than every other
// candidate's gets the marker (a toe on a foreign trajectory 40 mm away,
// its distance to the heel 17 mm short of the model's, pycgm's movement
// trial), unless another candidate holds the marker majority_ratio times as
// often (a skin marker drifts from its calibrated distances where a foreign
// point may keep them). Where the geometry names no clear winner, the track
// it fits best still gets the marker when that track also holds it
// majority_ratio times as often as every other candidate (pycgm's toe at the
// trial's start: its own track, 277 votes, 8.4 mm, against foreign ones of
// 12-16 votes, the nearest 11.2 mm). Where neither decides (a
// heel's near-copy, a second reconstruction of the heel marker 0-23 mm
// from it, keeps the heel-toe distance as well as the heel does), the
// marker keeps its point, unless the other track holds the marker
// majority_ratio times as often (a toe put on a foreign trajectory for a few
// of that track's frames, its own track held in most of its frames).
// Where several markers of one link are so contested in a frame, every
// labeling of them over their candidate tracks is first evaluated over the
// window, each marker on its track's points (not on the frames' labels), and
// a marker takes its track in the best one where every labeling with another
// track for it is clearly worse (a foot put on a wider marker set's points
// as a whole: each wrong point keeps the heel-toe distance with the other
// wrong one about as well as the right one would, the pair as a whole does
// not; pycgm's movement trial, seed 2).
// Two labelings of a run are so decided by the evaluation over the whole
// track instead of frame by frame. A label the check gives must lie within
// model_gate_m of its marker at the frame's tracking pose, or at the pose
// solved on the frame's labels with the changes (that pose is then the
// frame's tracking pose; the solve starts from the frame's tracking pose and,
// where that leaves a new label far, from the frame before's: a pose that
// followed wrong labels into a turned limb keeps a solve from it there);
// otherwise the pose is left as the passes solved it.
// The votes and the changes make one round; rounds go on until one changes
// nothing (max_rounds), each counting the votes again on the passes' labels
// the rounds before kept: a marker a round moved back to its own track no
// longer splits the votes of the track it held (nick_squat seed 5: RFSH on
// RBSH's point in 198 of 730 frames, RBSH's 531 short of a majority), and
// the labels a round gave are no votes (a track would vote the more for the
// marker it filled).

#include <cstdint>

#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"
#include "formats/stage/points_file.h"
#include "pipeline/labeling/trial_labels.h"

namespace mc {

struct TrackCheckOptions {
  // A track's point in the next frame lies within link_gate_m (per frame of
  // gap) plus link_speed_fraction x the track's last step of its
  // constant-velocity extrapolation; a track's first step, with no
  // velocity yet, within first_step_m.
  double link_gate_m = 0.015;
  double link_speed_fraction = 0.5;
  double first_step_m = 0.04;
  // A link is kept only when the second-nearest candidate, from the point's
  // side and from the track's, is this many times farther.
  double link_ratio = 2.5;
  // A track with no point in a frame may take one again this many frames
  // later (a dropped or hidden frame).
  int max_bridge_frames = 2;
  // The majority: its marker holds at least min_votes of the track's frames
  // and majority_ratio times the frames any other marker holds.
  int min_votes = 3;
  double majority_ratio = 4.0;
  // A run of a track's frames not labeled with its marker is relabeled
  // when other markers hold at most this many of them (its unlabeled
  // frames do not count: they are filled whatever the run's length).
  int max_exchange_frames = 30;
  // The point lies within this distance of its new marker at the frame's
  // tracking pose.
  double model_gate_m = 0.1;
  // The rigid-geometry judgement of a marker two tracks want: frames
  // before and after the frame (the window is 2 x rigid_window_frames + 1),
  // frames of the window each candidate track must have a point in with
  // one of the link's other markers labeled, and how much better the
  // winner's mean distance error must be than every other's: below
  // 1 / rigid_ratio of it and rigid_margin_m less.
  int rigid_window_frames = 10;
  int rigid_min_frames = 3;
  double rigid_ratio = 2.0;
  double rigid_margin_m = 0.005;
  // Rounds of votes and changes at most: each round counts the votes on the
  // labels the one before left (a marker moved back to its own track no
  // longer splits the votes of the track it held).
  int max_rounds = 3;

  // Throws std::invalid_argument naming the field and the rule it breaks.
  void Validate() const;
};

struct TrackCheckSummary {
  int64_t tracks = 0;         // tracks of at least two frames
  int64_t added = 0;          // marker-frames labeled on a point left free
  int64_t exchanged = 0;      // marker-frames relabeled on a point another marker held
  int64_t removed = 0;        // marker-frames unlabeled (their point went to the track's marker)
  int64_t rigid_decided = 0;  // marker-frames two tracks wanted, decided by the rigid geometry
  // Marker-frames of links several of whose markers two tracks wanted,
  // decided together by the link's rigid geometry.
  int64_t cluster_decided = 0;
  int64_t frames_changed = 0;
  int rounds = 0;  // rounds of votes run (the last changed nothing, or max_rounds were run)
};

// Checks and relabels `labels` in place (frames not tracked stay so); ik:
// the solve where a new label is far from the tracking pose.
TrackCheckSummary CheckAlongPointTracks(const Model& model, const PointsData& points,
                                        const TrackCheckOptions& options, const MarkerIkOptions& ik,
                                        TrialLabels* labels);

}  // namespace mc
