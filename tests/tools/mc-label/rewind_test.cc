// The rewind (pipeline/labeling/rewind.h): windows the forward pass tracked
// poorly are labeled again backwards and merged frame by frame. And the
// track check after it (pipeline/labeling/track_check.h): labels checked
// along the points' own tracks.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/util/options_check.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/truth.h"
#include "formats/subject/model_file.h"
#include "pipeline/labeling/label.h"
#include "pipeline/labeling/rewind.h"
#include "pipeline/labeling/track_check.h"
#include "pipeline/labeling/trial_labels.h"
#include "tests/tools/mc-label/label_trial.h"

namespace mc {
namespace {

using test::ModelPath;

// Whether some frame has one point under two labels.
bool SomePointLabeledTwice(const LabelsData& labels) {
  for (int t = 0; t < labels.num_frames; ++t) {
    std::vector<int32_t> taken;
    for (int m = 0; m < labels.num_markers(); ++m) {
      const int32_t p = labels.point_index[labels.Slot(t, m)];
      if (p < 0) continue;
      for (int32_t q : taken) {
        if (q == p) return true;
      }
      taken.push_back(p);
    }
  }
  return false;
}

// A whole arm hidden for a second comes back while the tracker carries it
// in the pose it was hidden in: forwards, its shoulder is re-acquired at
// once and some of the other six markers a few frames later (their points
// far from the held arm; 6 frames before the reach tries, 1-2 since). Their
// points can be followed back from there, so the rewind labels those frames
// from the side where the arm is labeled.
TEST(LabelRewind, LabelsTheFramesBeforeALateReacquisition) {
  test::TempDir dir;
  const Model model = ReadModelFile(ModelPath("human41"));
  constexpr int64_t kHideBegin = 40, kHideEnd = 70;  // 1 s at 30 Hz
  const std::vector<char> arm =
      test::SynthesizeHiddenLeftArm(dir, "t", model, kHideBegin, kHideEnd);
  const PointsData points = ReadPointsFile(dir.File("t.m3d.h5"));
  const TruthData truth = *ReadTruth(dir.File("t.m3d.h5"));

  // The rewind alone (the track check after it also gives the arm back:
  // below).
  LabelOptions no_rewind, rewind_only;
  no_rewind.rewind = false;
  no_rewind.track_check = rewind_only.track_check = false;
  const test::LabeledTrial before = LabelAndScore(dir, "t", ModelPath("human41"), "", no_rewind);
  const test::LabeledTrial after = LabelAndScore(dir, "t", ModelPath("human41"), "", rewind_only);
  const test::ChosenMarkersScore arm_before =
      test::ScoreChosenMarkers(before.labels, points, truth, arm, kHideEnd, kHideEnd + 15);
  const test::ChosenMarkersScore arm_after =
      test::ScoreChosenMarkers(after.labels, points, truth, arm, kHideEnd, kHideEnd + 15);
  std::printf(
      "arm back from hiding, 15 frames: %lld / %lld correct without the rewind, %lld with "
      "(rewind: %d windows, %lld frames run, %lld relabeled)\n  without: %s\n  with:    %s\n",
      static_cast<long long>(arm_before.correct), static_cast<long long>(arm_before.points),
      static_cast<long long>(arm_after.correct), after.summary.rewind_windows,
      static_cast<long long>(after.summary.rewind_frames_run),
      static_cast<long long>(after.summary.rewind_frames_relabeled),
      test::Describe(before.score).c_str(), test::Describe(after.score).c_str());

  // The trial shows what the rewind is for: forwards the arm comes back late
  // (measured: 101 of 105 correct; 69 before the forward pass's reach tries).
  ASSERT_LT(arm_before.correct, arm_before.points);
  EXPECT_EQ(before.summary.rewind_frames_relabeled, 0);
  // With it, the arm is labeled from its return on (measured: 105 of 105).
  EXPECT_EQ(arm_after.correct, arm_after.points);
  EXPECT_GT(after.summary.rewind_frames_relabeled, 0);
  EXPECT_GT(after.score.correct, before.score.correct) << test::Describe(after.score);
  EXPECT_LE(after.score.wrong, before.score.wrong);
  EXPECT_LE(after.score.swap_max_frames, 3);
  // No new ghost labels (a lone marker of the hidden arm may take one
  // forwards, tools/mc-label/README.md).
  const int64_t ghosts_before = test::LabelsOnGhosts(before.labels, dir.File("t.m3d.h5"));
  EXPECT_LE(test::LabelsOnGhosts(after.labels, dir.File("t.m3d.h5")), ghosts_before);
  EXPECT_FALSE(SomePointLabeledTwice(after.labels));
  // The re-acquired flag keeps its forward meaning in the frames the rewind
  // changed: each arm marker is flagged once, at its first frame back.
  for (int m = 0; m < model.num_markers(); ++m) {
    if (!arm[m]) continue;
    int flagged = 0;
    for (int64_t t = kHideEnd; t < kHideEnd + 15; ++t) {
      flagged += (after.labels.flags[after.labels.Slot(t, m)] & kLabelReacquired) != 0;
    }
    EXPECT_EQ(flagged, 1) << model.marker(m).name;
  }
  // The track check alone also gives the arm back: the arm's points are
  // followed from where forwards labels them back to their return.
  LabelOptions track_check_only;
  track_check_only.rewind = false;
  const test::LabeledTrial checked =
      LabelAndScore(dir, "t", ModelPath("human41"), "", track_check_only);
  EXPECT_EQ(
      test::ScoreChosenMarkers(checked.labels, points, truth, arm, kHideEnd, kHideEnd + 15).correct,
      arm_after.points);
  EXPECT_GT(checked.summary.track_check.added, 0);
  EXPECT_FALSE(SomePointLabeledTwice(checked.labels));
}

// The evaluation value that merges two passes' labels of one frame.
TEST(LabelRewind, EvaluationPrefersMoreLabelsThenAClearlyLowerResidual) {
  constexpr double kLimit = 0.008;  // the trial's outlier limit
  EXPECT_TRUE(Rewinder::FirstIsBetter(20, 0.0015, 19, 0.0005, kLimit));
  EXPECT_FALSE(Rewinder::FirstIsBetter(19, 0.0005, 20, 0.002, kLimit));
  EXPECT_TRUE(Rewinder::FirstIsBetter(20, 0.0004, 20, 0.0012, kLimit));
  // Within a factor of two the labeling already kept stays (ambiguous
  // pairs on ball joints fit either way).
  EXPECT_FALSE(Rewinder::FirstIsBetter(20, 0.0003, 20, 0.0004, kLimit));
  EXPECT_FALSE(Rewinder::FirstIsBetter(0, std::nan(""), 0, std::nan(""), kLimit));
  // One label more that costs more squared residual than an outlier would
  // (pycgm_movement seed 3 frame 222, limit ~21 mm: 37 labels at 11.3 mm
  // RMS, the heel on a ghost 58 mm off, against 36 at 3.7 mm) loses.
  EXPECT_FALSE(Rewinder::FirstIsBetter(37, 0.0113, 36, 0.0037, 0.021));
  EXPECT_TRUE(Rewinder::FirstIsBetter(37, 0.0040, 36, 0.0037, 0.021));
  EXPECT_TRUE(Rewinder::FirstIsBetter(20, std::nan(""), 19, 0.0005, kLimit));
}

// Validate() throws, naming "Options.field".
template <typename Options>
void ExpectRejected(const Options& options, const std::string& field) {
  try {
    options.Validate();
    FAIL() << field << " accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(LabelRewind, OptionsNameTheBrokenField) {
  RewindOptions options;
  options.Validate();
  options.agree_frames = 0;
  ExpectRejected(options, "RewindOptions.agree_frames");
}

// A walk along x (2 cm a frame) on the 20-marker human41 set, the points of
// each frame in a different order, labeled right by the passes except where
// a test breaks them.
struct TrackedWalk {
  static constexpr int64_t kFrames = 40;
  TrackedWalk() : model(ReadModelFile(ModelPath("human41"))), labels(kFrames, 0, 0), fk(model) {
    ReadMarkerSetFile((test::SourceDir() / "models" / "human41.markers20.yaml").string(), &model);
    fk = KinematicsData(model);
    const int M = model.num_markers();
    labels = TrialLabels(kFrames, M, model.num_dof());
    points.trial.frame_index.resize(kFrames);
    points.offsets.assign(1, 0);
    for (int64_t t = 0; t < kFrames; ++t) {
      points.trial.frame_index[t] = t;
      Eigen::VectorXd q = model.DefaultPose();
      q[0] += 0.02 * static_cast<double>(t);
      ForwardKinematics(model, q, &fk);
      for (int i = 0; i < M; ++i) {
        const int m = static_cast<int>((i * 7 + t) % M);  // point i is marker m's
        points.position.push_back(fk.marker_in_world[m]);
        labels.point_of_marker[t * M + m] = i;
        labels.flags[t * M + m] = kLabelMeasured;
        labels.confidence[t * M + m] = 1;
      }
      points.offsets.push_back(static_cast<int64_t>(points.position.size()));
      std::copy_n(q.data(), q.size(), &labels.q[t * model.num_dof()]);
      labels.rms_residual_m[t] = 0.001f;
      labels.tracked[t] = 1;
    }
    truth = labels.point_of_marker;
  }
  int32_t& Label(int64_t t, const char* marker) {
    return labels.point_of_marker[t * model.num_markers() + model.FindMarker(marker)];
  }
  int32_t Truth(int64_t t, const char* marker) const {
    return truth[t * model.num_markers() + model.FindMarker(marker)];
  }
  // Adds a point at x to frame t; returns its index there.
  int32_t AddPoint(int64_t t, const Eigen::Vector3d& x) {
    const int64_t g = points.offsets[t + 1];
    points.position.insert(points.position.begin() + g, x);
    for (int64_t u = t + 1; u <= kFrames; ++u) ++points.offsets[u];
    return static_cast<int32_t>(g - points.offsets[t]);
  }
  // Adds a point at marker's point + offset in every frame (a trajectory
  // that follows the marker); frames from `held_from` to before
  // `held_until` label the marker on it.
  void AddFollower(const char* marker, const Eigen::Vector3d& offset, int64_t held_until,
                   int64_t held_from = 0) {
    const int m = model.FindMarker(marker);
    for (int64_t t = 0; t < kFrames; ++t) {
      const int32_t follower =
          AddPoint(t, points.position[points.offsets[t] + Truth(t, marker)] + offset);
      if (t >= held_from && t < held_until) {
        labels.point_of_marker[t * model.num_markers() + m] = follower;
      }
    }
  }
  // Removes marker's point from frame t (hidden there).
  void Hide(int64_t t, const char* marker) {
    const int32_t p = Truth(t, marker);
    const int64_t g = points.offsets[t] + p;
    points.position.erase(points.position.begin() + g);
    for (int64_t u = t + 1; u <= kFrames; ++u) --points.offsets[u];
    for (int m = 0; m < model.num_markers(); ++m) {
      int32_t& q = labels.point_of_marker[t * model.num_markers() + m];
      int32_t& r = truth[t * model.num_markers() + m];
      if (r == p) q = r = -1;
      if (q > p) --q;
      if (r > p) --r;
    }
  }
  Model model;
  PointsData points;
  TrialLabels labels;
  KinematicsData fk;
  std::vector<int32_t> truth;
};

// A marker the outlier test dropped for 20 frames while its point was
// there, a pair exchanged for two frames, and an arm back from hiding with
// the wrist's label on the elbow's point for five frames: the tracks of the
// points give every label back, and the re-acquired flag of the dropped
// marker's return goes (no gap is left).
TEST(LabelTrackCheck, GivesBackDroppedAndExchangedLabelsAlongThePointTracks) {
  TrackedWalk walk;
  const int M = walk.model.num_markers();
  for (int64_t t = 10; t < 30; ++t) walk.Label(t, "LFWT") = -1;
  walk.labels.flags[30 * M + walk.model.FindMarker("LFWT")] |= kLabelReacquired;
  for (int64_t t = 15; t < 17; ++t) std::swap(walk.Label(t, "LWRB"), walk.Label(t, "LFIN"));
  for (int64_t t = 0; t < 5; ++t) {
    walk.Label(t, "RWRB") = walk.Truth(t, "RELB");
    walk.Label(t, "RELB") = -1;
  }
  ASSERT_NE(walk.labels.point_of_marker, walk.truth);
  const TrackCheckSummary summary =
      CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                            TrackerOptions::DefaultIkOptions(), &walk.labels);
  EXPECT_EQ(walk.labels.point_of_marker, walk.truth);
  EXPECT_EQ(summary.added, 20);                 // LFWT
  EXPECT_EQ(summary.exchanged, 2 * 2 + 2 * 5);  // the pair; RELB and RWRB
  EXPECT_EQ(summary.removed, 0);
  EXPECT_EQ(walk.labels.flags[30 * M + walk.model.FindMarker("LFWT")], kLabelMeasured);
  EXPECT_EQ(walk.labels.flags[15 * M + walk.model.FindMarker("LWRB")],
            kLabelMeasured | kLabelRelabeled);
}

// A marker dropped for 31 frames while its point was there, and in two of
// those frames another marker (the hand's, its own point left free) on that
// point (btk_shoulder: RWRA dropped in frames 134-198, RFIN on its point
// now and then): two 1-frame exchanges and 29 frames to fill, not one
// 31-frame run held by another marker, which is past max_exchange_frames.
TEST(LabelTrackCheck, FillsALongDropWhoseFramesAnotherMarkerTookNowAndThen) {
  TrackedWalk walk;
  for (int64_t t = 5; t < 36; ++t) walk.Label(t, "RWRB") = -1;
  for (int64_t t : {12, 27}) {
    walk.Label(t, "RFIN") = walk.Truth(t, "RWRB");
  }
  ASSERT_GT(31, TrackCheckOptions().max_exchange_frames);
  const TrackCheckSummary summary =
      CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                            TrackerOptions::DefaultIkOptions(), &walk.labels);
  EXPECT_EQ(walk.labels.point_of_marker, walk.truth);
  EXPECT_EQ(summary.added, 29);         // RWRB's frames no marker held
  EXPECT_EQ(summary.exchanged, 2 * 2);  // RWRB and RFIN at frames 12 and 27
}

// At a track's start the point may have been linked wrong (a hand passing
// the hip while the hip's point is hidden): a run there held by another
// marker is relabeled only when that marker gets a point of its own track.
// With the wrist's own point hidden, nothing changes; nor on a track
// without a clear majority.
TEST(LabelTrackCheck, KeepsARunAtATracksEndWhoseMarkerHasNoOtherPoint) {
  TrackedWalk walk;
  for (int64_t t = 0; t < 5; ++t) {
    walk.Hide(t, "RWRB");
    walk.Label(t, "RWRB") = walk.Truth(t, "RELB");
    walk.Label(t, "RELB") = -1;
  }
  for (int64_t t = 20; t < 40; ++t) std::swap(walk.Label(t, "LWRB"), walk.Label(t, "LFIN"));
  const std::vector<int32_t> before = walk.labels.point_of_marker;
  const TrackCheckSummary summary =
      CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                            TrackerOptions::DefaultIkOptions(), &walk.labels);
  EXPECT_EQ(walk.labels.point_of_marker, before);
  EXPECT_EQ(summary.frames_changed, 0);
  EXPECT_GT(summary.tracks, 0);
}

// A track that follows a marker 3 cm away (a C3D's own unlabeled
// trajectory) and holds its label in most frames does not take the marker
// from its own point where the marker's own track holds it too.
TEST(LabelTrackCheck, AFollowerTrackDoesNotTakeAMarkerItsOwnTrackHolds) {
  TrackedWalk walk;
  walk.AddFollower("LFWT", Eigen::Vector3d(0, 0, 0.03), 30);
  const std::vector<int32_t> before = walk.labels.point_of_marker;
  const TrackCheckSummary summary =
      CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                            TrackerOptions::DefaultIkOptions(), &walk.labels);
  EXPECT_EQ(walk.labels.point_of_marker, before);
  EXPECT_EQ(summary.frames_changed, 0);
}

// A track of a point the model has no marker for (pycgm's movement trial:
// Vicon's own unlabeled foot trajectories, 55-60 mm from the heel), held by a
// marker in its first frames while the marker's own point was free, votes for
// that marker along its whole length; where the marker's own track is too
// broken to vote (seen 2 frames in 5), the check must not move the marker
// off its own point onto the farther free one.
TEST(LabelTrackCheck, DoesNotMoveALabeledMarkerToAFartherFreePoint) {
  TrackedWalk walk;
  walk.AddFollower("LFWT", Eigen::Vector3d(0, 0.055, 0), 10);
  for (int64_t t = 10; t < TrackedWalk::kFrames; ++t) {
    if (t % 5 >= 2) walk.Hide(t, "LFWT");
  }
  CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                        TrackerOptions::DefaultIkOptions(), &walk.labels);
  int own = 0;
  for (int64_t t = 10; t < TrackedWalk::kFrames; ++t) {
    if (t % 5 >= 2) continue;
    EXPECT_EQ(walk.Label(t, "LFWT"), walk.Truth(t, "LFWT")) << "frame " << t;
    ++own;
  }
  EXPECT_EQ(own, 12);
}

// The tracker put a toe on a foreign point 55 mm away (a wider marker
// set's trajectory that moves with the foot: pycgm's movement trial) for 5
// frames of the 40 that point's track lasts, while the toe's own track
// holds it in the other 35: both tracks vote for the toe, and the one that
// holds it majority_ratio times as often gives it back its own point.
TEST(LabelTrackCheck, TheMarkersOwnTrackWinsOverAForeignTrackItHeldAFewFrames) {
  TrackedWalk walk;
  walk.AddFollower("LTOE", Eigen::Vector3d(0, 0, 0.055), 25, 20);
  const TrackCheckSummary summary =
      CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                            TrackerOptions::DefaultIkOptions(), &walk.labels);
  for (int64_t t = 0; t < TrackedWalk::kFrames; ++t) {
    EXPECT_EQ(walk.Label(t, "LTOE"), walk.Truth(t, "LTOE")) << "frame " << t;
  }
  EXPECT_EQ(summary.exchanged, 5);
}

// Whether the track check leaves every label as it is with the rigid
// geometry's margin out of reach (no clear geometric winner anywhere).
bool NothingMovesWithTheRigidMarginOutOfReach(TrackedWalk* walk) {
  const std::vector<int32_t> before = walk->labels.point_of_marker;
  TrackCheckOptions options;
  options.rigid_margin_m = 1;
  CheckAlongPointTracks(walk->model, walk->points, options, TrackerOptions::DefaultIkOptions(),
                        &walk->labels);
  return walk->labels.point_of_marker == before;
}

// Three tracks want one marker: its own (held in 30 of 40 frames) and two
// foreign trajectories 60 mm away that it was put on for 5 frames each
// (pycgm's movement trial: a toe on the wider marker set's points around
// it, its own track and three foreign ones all voting for it). The link's
// rigid geometry (the foreign points 10-45 mm off on average the calibrated
// distances to the pelvis's other markers) gives it back its own point, and
// keeps it there where it holds it. Where the geometry alone does not decide
// (the margin out of reach; pycgm seeds 3 and 4: the toe's own track 8.1-8.4
// mm mean error against a foreign one's 11.2), the track it fits best still
// wins when it also holds the marker majority_ratio times as often as every
// other candidate (30 against 5 frames); with 20 against 10, nothing moves.
TEST(LabelTrackCheck, TheLinksRigidGeometryPicksAmongTracksThatWantOneMarker) {
  TrackedWalk walk;
  walk.AddFollower("LFWT", Eigen::Vector3d(0, 0.06, 0), 5, 0);
  walk.AddFollower("LFWT", Eigen::Vector3d(0, 0, -0.06), 10, 5);
  const TrackCheckSummary summary =
      CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                            TrackerOptions::DefaultIkOptions(), &walk.labels);
  for (int64_t t = 0; t < TrackedWalk::kFrames; ++t) {
    EXPECT_EQ(walk.Label(t, "LFWT"), walk.Truth(t, "LFWT")) << "frame " << t;
  }
  EXPECT_EQ(summary.exchanged, 10);
  EXPECT_EQ(summary.rigid_decided, TrackedWalk::kFrames);
  // Without a clear geometric winner (the margin out of reach), the best
  // fitting track that also holds the marker 4 x as often as each other
  // candidate (30 against 5 frames) gets it back.
  TrackedWalk tied;
  tied.AddFollower("LFWT", Eigen::Vector3d(0, 0.06, 0), 5, 0);
  tied.AddFollower("LFWT", Eigen::Vector3d(0, 0, -0.06), 10, 5);
  TrackCheckOptions out_of_reach;
  out_of_reach.rigid_margin_m = 1;
  const TrackCheckSummary by_votes = CheckAlongPointTracks(
      tied.model, tied.points, out_of_reach, TrackerOptions::DefaultIkOptions(), &tied.labels);
  for (int64_t t = 0; t < TrackedWalk::kFrames; ++t) {
    EXPECT_EQ(tied.Label(t, "LFWT"), tied.Truth(t, "LFWT")) << "frame " << t;
  }
  EXPECT_EQ(by_votes.exchanged, 10);
  // With 20 against 10 frames neither cue decides: nothing moves.
  TrackedWalk even;
  even.AddFollower("LFWT", Eigen::Vector3d(0, 0.06, 0), 10, 0);
  even.AddFollower("LFWT", Eigen::Vector3d(0, 0, -0.06), 20, 10);
  EXPECT_TRUE(NothingMovesWithTheRigidMarginOutOfReach(&even));
}

// A link's two markers put on foreign trajectories together for 20 of 40
// frames (pycgm's movement trial, seed 2: a foot on the wider marker set's
// points as a whole, heel and toe 41-53 mm off). The foreign points are 81
// mm from their markers, each 24 mm off its calibrated distance to the
// other marker's own point, and the two 20 mm off theirs to each other:
// judged one marker at a time against the labels beside it, neither track
// is clearly better (24 against 20 mm), and both stay wrong; judged as
// labelings of the whole link over the window (own 0, mixed 24, foreign 20
// mm), the own tracks win in every frame.
TEST(LabelTrackCheck, TwoMarkersOfALinkOnForeignTracksAreDecidedTogether) {
  TrackedWalk walk;
  const Eigen::Vector3d front = walk.points.position[walk.Truth(0, "LFHD")];
  const Eigen::Vector3d back = walk.points.position[walk.Truth(0, "RBHD")];
  const Eigen::Vector3d along = (front - back).normalized();
  const Eigen::Vector3d across = along.cross(Eigen::Vector3d::UnitZ()).normalized();
  walk.AddFollower("LFHD", 0.010 * along + 0.08 * across, 25, 5);
  walk.AddFollower("RBHD", -0.010 * along + 0.08 * across, 25, 5);
  const int64_t g = walk.points.offsets[10];
  const double calibrated = (front - back).norm();
  ASSERT_NEAR((walk.points.position[g + walk.Label(10, "LFHD")] -
               walk.points.position[g + walk.Label(10, "RBHD")])
                      .norm() -
                  calibrated,
              0.020, 0.001);
  const TrackCheckSummary summary =
      CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                            TrackerOptions::DefaultIkOptions(), &walk.labels);
  for (int64_t t = 0; t < TrackedWalk::kFrames; ++t) {
    EXPECT_EQ(walk.Label(t, "LFHD"), walk.Truth(t, "LFHD")) << "frame " << t;
    EXPECT_EQ(walk.Label(t, "RBHD"), walk.Truth(t, "RBHD")) << "frame " << t;
  }
  EXPECT_EQ(summary.exchanged, 2 * 20);
  EXPECT_EQ(summary.cluster_decided, 2 * TrackedWalk::kFrames);
  EXPECT_EQ(summary.rigid_decided, 0);
  // Without a clear winner over the window (the margin out of reach),
  // nothing moves.
  TrackedWalk tied;
  tied.AddFollower("LFHD", 0.010 * along + 0.08 * across, 25, 5);
  tied.AddFollower("RBHD", -0.010 * along + 0.08 * across, 25, 5);
  EXPECT_TRUE(NothingMovesWithTheRigidMarginOutOfReach(&tied));
}

// A toe's own point back from hiding beside a trajectory the model has no
// marker for, 39 mm away, that moves with the foot (pycgm's movement trial:
// a wider marker set's forefoot point) and was tracked while the toe was
// hidden: the toe's new track's first step (20 mm, no velocity yet) has the
// foreign point within link_ratio of it, so in one round of linking it never
// links and the toe's own points stay one-frame tracks that no rule sees.
// A point the foreign track took unambiguously is no rival in the next
// round: the toe's own track forms, and the 5 frames the tracker put the
// toe on the foreign point go back to its own.
TEST(LabelTrackCheck, AMarkersOwnTrackFormsBesideATrackedForeignPoint) {
  TrackedWalk walk;
  walk.AddFollower("LTOE", Eigen::Vector3d(0, 0.039, 0), 25, 20);
  for (int64_t t = 0; t < 3; ++t) walk.Hide(t, "LTOE");
  const TrackCheckSummary summary =
      CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(),
                            TrackerOptions::DefaultIkOptions(), &walk.labels);
  for (int64_t t = 3; t < TrackedWalk::kFrames; ++t) {
    EXPECT_EQ(walk.Label(t, "LTOE"), walk.Truth(t, "LTOE")) << "frame " << t;
  }
  EXPECT_EQ(summary.exchanged, 5);
}

// A marker put on another's point for a few frames while its own point was
// free splits that point's track's votes: the track's own marker, dropped
// there and in some more frames, holds it in 24 frames against the
// intruder's 8, short of the majority (nick_squat seed 5: RFSH on RBSH's
// point in 198 of that track's 730 frames, RBSH left unlabeled in 197).
// The first round gives the intruder back its own points; the second,
// counting the votes again, gives the track's marker its 16 frames. With
// one round they stay unlabeled.
TEST(LabelTrackCheck, ARoundAfterAMarkerWentBackToItsOwnTrackCountsTheVotesAgain) {
  for (const int rounds : {1, 3}) {
    TrackedWalk walk;
    for (int64_t t = 5; t < 13; ++t) {
      walk.Label(t, "LFWT") = walk.Truth(t, "RKNE");
      walk.Label(t, "RKNE") = -1;
    }
    for (int64_t t = 20; t < 28; ++t) walk.Label(t, "RKNE") = -1;
    TrackCheckOptions options;
    options.max_rounds = rounds;
    const TrackCheckSummary summary = CheckAlongPointTracks(
        walk.model, walk.points, options, TrackerOptions::DefaultIkOptions(), &walk.labels);
    for (int64_t t = 5; t < 13; ++t) {
      EXPECT_EQ(walk.Label(t, "LFWT"), walk.Truth(t, "LFWT"))
          << "rounds " << rounds << " frame " << t;
    }
    int rkne_unlabeled = 0;
    for (int64_t t = 0; t < TrackedWalk::kFrames; ++t) rkne_unlabeled += walk.Label(t, "RKNE") < 0;
    if (rounds == 1) {
      EXPECT_EQ(rkne_unlabeled, 16);
      EXPECT_EQ(summary.rounds, 1);
    } else {
      EXPECT_EQ(walk.labels.point_of_marker, walk.truth);
      EXPECT_EQ(summary.added, 16);  // RKNE, in the second round
      EXPECT_EQ(summary.rounds, 3);  // the third changed nothing
    }
  }
}

// A frame whose tracking pose followed wrong labels (here the body turned
// half round) puts a marker's own point far from it; the pose solved on the
// frame's labels from that pose stays turned (one iteration here; nick_squat
// seed 1: a forearm turned at the trial's end), so the check solves again
// from the frame before's pose, and the marker gets its point back there.
TEST(LabelTrackCheck, ASolveFromTheFrameBeforesPoseGivesBackALabelFarFromATurnedPose) {
  for (const bool turned : {false, true}) {
    TrackedWalk walk;
    const int dof = walk.model.num_dof();
    walk.Label(20, "RKNE") = -1;
    if (turned) walk.labels.q[20 * dof + 5] += 3.0;  // the root turned 172 deg
    MarkerIkOptions ik = TrackerOptions::DefaultIkOptions();
    ik.max_iterations = 1;
    const TrackCheckSummary summary =
        CheckAlongPointTracks(walk.model, walk.points, TrackCheckOptions(), ik, &walk.labels);
    EXPECT_EQ(walk.labels.point_of_marker, walk.truth) << "turned " << turned;
    EXPECT_EQ(summary.added, 1);
    if (turned) {  // the frame's tracking pose is the solved one now
      EXPECT_LT(std::abs(walk.labels.q[20 * dof + 5] - walk.labels.q[19 * dof + 5]), 0.1);
    }
  }
}

TEST(LabelTrackCheck, OptionsNameTheBrokenField) {
  TrackCheckOptions options;
  options.Validate();
  options.link_ratio = 0.5;
  ExpectRejected(options, "TrackCheckOptions.link_ratio");
  options = TrackCheckOptions();
  options.max_rounds = 0;
  ExpectRejected(options, "TrackCheckOptions.max_rounds");
}

}  // namespace
}  // namespace mc
