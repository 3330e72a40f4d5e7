// The mc-eval metrics on in-memory data, checked exactly.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geometry/rotation.h"
#include "core/kinematics/kinematics.h"
#include "formats/subject/model_file.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-eval/eval_test_data.h"
#include "tools/mc-eval/eval_common.h"
#include "tools/mc-eval/report.h"
#include "tools/mc-eval/score_centroids.h"
#include "tools/mc-eval/score_labels.h"
#include "tools/mc-eval/score_points.h"
#include "tools/mc-eval/score_pose.h"

namespace mc {
namespace {

using eval_test::ExpectInputError;
using eval_test::kNaN;
using eval_test::MakeTruth;
using eval_test::TruePosition;

// ---------------------------------------------------------------- matching

TEST(GreedyMatch, TakesTheClosestPairFirstAndMatchesOneToOne) {
  // a0 at 0, a1 at 1; b0 at 0.4, b1 at 3. b0 is closest to a0 (0.4) and a1
  // (0.6): a0 gets it, a1 falls to b1 (2.0) only when the gate allows.
  const double a[] = {0.0, 1.0}, b[] = {0.4, 3.0};
  auto distance = [&](int i, int j) { return std::fabs(a[i] - b[j]); };
  std::vector<MatchPair> pairs = GreedyMatch(2, 2, distance, 1.0);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].a, 0);
  EXPECT_EQ(pairs[0].b, 0);
  EXPECT_DOUBLE_EQ(pairs[0].distance, 0.4);
  pairs = GreedyMatch(2, 2, distance, 2.0);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[1].a, 1);
  EXPECT_EQ(pairs[1].b, 1);
}

TEST(GreedyMatch, GateIsInclusiveAndNaNNeverMatches) {
  auto distance = [](int i, int) { return i == 0 ? 2.0 : kNaN; };
  std::vector<MatchPair> pairs = GreedyMatch(2, 1, distance, 2.0);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].a, 0);
  EXPECT_TRUE(GreedyMatch(2, 1, distance, 1.999).empty());
}

TEST(ReconstructableMarkers, NeedsTwoCamerasThatSeeTheMarker) {
  // Marker 1 is seen by camera 0 only; marker 2 by no camera in frame 1.
  const TruthData truth = MakeTruth(2, 3, 3, [](int f, int c, int m) {
    if (m == 1) return c == 0;
    if (m == 2 && f == 1) return false;
    return true;
  });
  EXPECT_EQ(ReconstructableMarkers(truth), (std::vector<uint8_t>{1, 0, 1, 1, 0, 0}));
  // Without projections: wherever the true position is known.
  TruthData positions_only = truth;
  positions_only.projection_offsets.clear();
  positions_only.marker_position[3 * 4] = kNaN;  // frame 1, marker 1
  EXPECT_EQ(ReconstructableMarkers(positions_only), (std::vector<uint8_t>{1, 1, 1, 1, 0, 1}));
}

// ---------------------------------------------------------------- centroids

TEST(ScoreCentroids, TruthAgainstItselfIsPerfect) {
  const TruthData truth = MakeTruth(4, 3, 2);
  const CentroidScore s = ScoreCentroids(eval_test::PerfectCentroids(truth), truth, 2.0);
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.cameras, 2);
  EXPECT_EQ(s.camera_frames, 8);
  EXPECT_EQ(s.visible, 24);
  EXPECT_EQ(s.matched, 24);
  EXPECT_EQ(s.false_blobs, 0);
  EXPECT_EQ(s.rms_px, 0.0);
  EXPECT_EQ(s.max_px, 0.0);
  EXPECT_EQ(s.bias_x_px, 0.0);
  EXPECT_EQ(s.detection_rate, 1.0);
  EXPECT_EQ(s.false_blob_rate, 0.0);
}

TEST(ScoreCentroids, PlantedOffsetGivesExactErrorsAndBias) {
  const TruthData truth = MakeTruth(3, 2, 2);
  CentroidsData centroids = eval_test::PerfectCentroids(truth);
  // Every centroid off by (+0.375, -0.5): |e| = 0.625, all exact in float.
  for (Centroid& c : centroids.centroids) {
    c.x += 0.375f;
    c.y -= 0.5f;
  }
  // One centroid of camera-frame (0, 0) further off, (+0.75, +1.0): |e| = 1.25.
  centroids.centroids[0].x += 0.375f;
  centroids.centroids[0].y += 1.5f;
  const CentroidScore s = ScoreCentroids(centroids, truth, 2.0);
  EXPECT_EQ(s.matched, 12);
  const double sum_squares = 11 * 0.625 * 0.625 + 1.25 * 1.25;
  EXPECT_DOUBLE_EQ(s.rms_px, std::sqrt(sum_squares / 12));
  EXPECT_DOUBLE_EQ(s.max_px, 1.25);
  EXPECT_DOUBLE_EQ(s.bias_x_px, (11 * 0.375 + 0.75) / 12);
  EXPECT_DOUBLE_EQ(s.bias_y_px, (11 * -0.5 + 1.0) / 12);
  EXPECT_DOUBLE_EQ(s.rms_x_px, std::sqrt((11 * 0.375 * 0.375 + 0.75 * 0.75) / 12));
  EXPECT_DOUBLE_EQ(s.rms_y_px, std::sqrt((11 * 0.25 + 1.0) / 12));
}

TEST(ScoreCentroids, MissesFalseBlobsGateAndMissingCameraFrames) {
  // 2 frames, 3 markers, 2 cameras; marker 2 hidden from camera 1 in frame 0.
  const TruthData truth =
      MakeTruth(2, 3, 2, [](int f, int c, int m) { return !(f == 0 && c == 1 && m == 2); });
  CentroidsData centroids = eval_test::PerfectCentroids(truth);
  std::vector<std::vector<Centroid>> rows = eval_test::CentroidRows(centroids);
  // Row 0 (frame 0, camera 0): marker 1's centroid 3 px off in x (beyond a
  // 2 px gate), plus a ghost far from every projection.
  rows[0][1].x += 3.0f;
  Centroid ghost;
  ghost.x = 900;
  ghost.y = 900;
  rows[0].push_back(ghost);
  // Row 3 (frame 1, camera 1) is missing: its centroids do not count.
  rows[3].push_back(ghost);
  eval_test::SetCentroids(&centroids, rows);
  centroids.status[3] = static_cast<uint8_t>(FrameStatus::kMissing);

  CentroidScore s = ScoreCentroids(centroids, truth, 2.0);
  EXPECT_EQ(s.camera_frames, 3);
  EXPECT_EQ(s.missing_camera_frames, 1);
  EXPECT_EQ(s.visible, 3 + 2 + 3);  // rows 0, 1, 2
  EXPECT_EQ(s.centroids, 4 + 2 + 3);
  EXPECT_EQ(s.matched, 7);
  EXPECT_EQ(s.false_blobs, 2);  // the far-off centroid and the ghost
  EXPECT_DOUBLE_EQ(s.detection_rate, 7.0 / 8.0);
  EXPECT_DOUBLE_EQ(s.false_blob_rate, 2.0 / 3.0);
  EXPECT_EQ(s.rms_px, 0.0);

  // A 4 px gate takes the far-off centroid in: 8 matched, error 3 px.
  s = ScoreCentroids(centroids, truth, 4.0);
  EXPECT_EQ(s.matched, 8);
  EXPECT_EQ(s.false_blobs, 1);
  EXPECT_DOUBLE_EQ(s.max_px, 3.0);
  EXPECT_DOUBLE_EQ(s.rms_px, std::sqrt(9.0 / 8.0));
  EXPECT_DOUBLE_EQ(s.detection_rate, 1.0);
}

TEST(ScoreCentroids, OneCentroidServesOneProjectionOnly) {
  // Two markers whose projections are 1 px apart (a merged blob): the one
  // centroid between them, nearer marker 0, matches marker 0; marker 1 is
  // not detected.
  TruthData truth = MakeTruth(1, 2, 1);
  truth.projection_x[1] = truth.projection_x[0] + 1.0f;
  CentroidsData centroids = eval_test::PerfectCentroids(truth);
  std::vector<std::vector<Centroid>> rows = eval_test::CentroidRows(centroids);
  rows[0].resize(1);
  rows[0][0].x = truth.projection_x[0] + 0.25f;
  eval_test::SetCentroids(&centroids, rows);
  const CentroidScore s = ScoreCentroids(centroids, truth, 2.0);
  EXPECT_EQ(s.matched, 1);
  EXPECT_EQ(s.false_blobs, 0);
  EXPECT_DOUBLE_EQ(s.rms_px, 0.25);
  EXPECT_DOUBLE_EQ(s.detection_rate, 0.5);
}

TEST(ScoreCentroids, CamerasAreMatchedByIdAndUnknownOnesRefused) {
  const TruthData truth = MakeTruth(2, 2, 2);
  CentroidsData centroids = eval_test::PerfectCentroids(truth);
  // The file lists only camera 1 (under its id): still perfect.
  CentroidsData one_camera;
  one_camera.trial = centroids.trial;
  one_camera.camera_ids = {"cam1"};
  one_camera.image_sizes = {{1024, 1024}};
  std::vector<std::vector<Centroid>> rows = eval_test::CentroidRows(centroids);
  eval_test::SetCentroids(&one_camera, {rows[1], rows[3]});
  one_camera.status.assign(2, 0);
  const CentroidScore s = ScoreCentroids(one_camera, truth, 2.0);
  EXPECT_EQ(s.matched, 4);
  EXPECT_EQ(s.detection_rate, 1.0);

  one_camera.camera_ids = {"cam7"};
  const InputError e = ExpectInputError([&] { ScoreCentroids(one_camera, truth, 2.0); });
  EXPECT_CONTAINS(e.what(), "cam7");
  EXPECT_EQ(e.place(), "/camera_ids");
}

TEST(ScoreCentroids, FrameCountMismatchIsAnInputError) {
  const TruthData truth = MakeTruth(3, 2, 2);
  const CentroidsData centroids = eval_test::PerfectCentroids(MakeTruth(2, 2, 2));
  const InputError e = ExpectInputError([&] { ScoreCentroids(centroids, truth, 2.0); });
  EXPECT_CONTAINS(e.what(), "2 frames but its truth 3");
}

// ---------------------------------------------------------------- points

TEST(ScorePoints, TruthAgainstItselfIsPerfect) {
  const TruthData truth = MakeTruth(5, 4, 3);
  const PointScore s = ScorePoints(eval_test::PerfectPoints(truth), truth, 0.015);
  EXPECT_EQ(s.frames, 5);
  EXPECT_EQ(s.points, 20);
  EXPECT_EQ(s.matched, 20);
  EXPECT_EQ(s.reconstructable, 20);
  EXPECT_EQ(s.missed, 0);
  EXPECT_EQ(s.ghosts, 0);
  EXPECT_EQ(s.rms_mm, 0.0);
  EXPECT_EQ(s.max_mm, 0.0);
  EXPECT_EQ(s.missed_rate, 0.0);
  EXPECT_EQ(s.ghost_rate, 0.0);
}

TEST(ScorePoints, ErrorsGhostsMissesAndGate) {
  // 3 frames, 3 markers, 3 cameras. Marker 2 is seen by one camera only in
  // frame 2: not reconstructable there, so its lack of a point is no miss.
  const TruthData truth =
      MakeTruth(3, 3, 3, [](int f, int c, int m) { return !(f == 2 && m == 2 && c > 0); });
  PointsData points = eval_test::PerfectPoints(truth);
  ASSERT_EQ(points.num_points(), 8);
  // Frame 0: every point 5 mm off (3, 4, 0 mm).
  for (int64_t i = points.offsets[0]; i < points.offsets[1]; ++i) {
    points.position[i] += Eigen::Vector3d(0.003, 0.004, 0);
  }
  // Frame 1: marker 1's point 20 mm off (a miss and a ghost at a 15 mm gate),
  // plus a ghost far from everything.
  points.position[points.offsets[1] + 1] += Eigen::Vector3d(0, 0, 0.020);
  eval_test::AddPoint(&points, 1, Eigen::Vector3d(5, 5, 5));

  PointScore s = ScorePoints(points, truth, 0.015);
  EXPECT_EQ(s.points, 9);
  EXPECT_EQ(s.reconstructable, 8);
  EXPECT_EQ(s.matched, 7);
  EXPECT_EQ(s.missed, 1);
  EXPECT_EQ(s.ghosts, 2);
  EXPECT_NEAR(s.max_mm, 5.0, 1e-9);
  EXPECT_NEAR(s.rms_mm, std::sqrt(3 * 25.0 / 7), 1e-9);
  EXPECT_DOUBLE_EQ(s.missed_rate, 1.0 / 8);
  EXPECT_DOUBLE_EQ(s.ghost_rate, 2.0 / 9);

  // A 25 mm gate matches the 20 mm point.
  s = ScorePoints(points, truth, 0.025);
  EXPECT_EQ(s.matched, 8);
  EXPECT_EQ(s.missed, 0);
  EXPECT_EQ(s.ghosts, 1);
  EXPECT_NEAR(s.max_mm, 20.0, 1e-9);
  EXPECT_NEAR(s.rms_mm, std::sqrt((3 * 25.0 + 400.0) / 8), 1e-9);
}

TEST(ScorePoints, APointOnAnUnreconstructableMarkerIsNoGhost) {
  const TruthData truth = MakeTruth(1, 2, 2, [](int, int c, int m) { return m == 0 || c == 0; });
  PointsData points = eval_test::PerfectPoints(truth);
  eval_test::AddPoint(&points, 0, TruePosition(0, 1));
  const PointScore s = ScorePoints(points, truth, 0.015);
  EXPECT_EQ(s.reconstructable, 1);
  EXPECT_EQ(s.matched, 2);
  EXPECT_EQ(s.ghosts, 0);
  EXPECT_EQ(s.missed, 0);
}

// ---------------------------------------------------------------- labels

TEST(ScoreLabels, TruthAgainstItselfIsPerfect) {
  const TruthData truth = MakeTruth(6, 4, 2);
  const LabelScore s = ScoreLabels(eval_test::PerfectLabels(truth), truth, 0.015);
  EXPECT_EQ(s.marker_frames, 24);
  EXPECT_EQ(s.correct, 24);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_EQ(s.unlabeled, 0);
  EXPECT_EQ(s.swaps, 0);
  EXPECT_EQ(s.swap_max_frames, 0);
  EXPECT_TRUE(std::isnan(s.swap_mean_frames));
  EXPECT_EQ(s.correct_rate, 1.0);
  EXPECT_EQ(s.marker_frames_with_point, 24);
  EXPECT_EQ(s.correct_rate_with_point, 1.0);
  EXPECT_EQ(s.rms_mm, 0.0);
}

TEST(ScoreLabels, AnExchangeOfTwoLabelsForFiveFramesIsTwoRunsOfFive) {
  const TruthData truth = MakeTruth(10, 4, 2);
  LabelsData labels = eval_test::PerfectLabels(truth);
  for (int f = 3; f < 8; ++f) {
    eval_test::SetLabel(&labels, f, 1, TruePosition(f, 2));
    eval_test::SetLabel(&labels, f, 2, TruePosition(f, 1));
  }
  const LabelScore s = ScoreLabels(labels, truth, 0.015);
  EXPECT_EQ(s.marker_frames, 40);
  EXPECT_EQ(s.wrong, 10);
  EXPECT_EQ(s.correct, 30);
  EXPECT_EQ(s.swaps, 2);
  EXPECT_EQ(s.swap_max_frames, 5);
  EXPECT_DOUBLE_EQ(s.swap_mean_frames, 5.0);
  EXPECT_DOUBLE_EQ(s.correct_rate, 30.0 / 40);
}

// Wrong runs per marker and per link of the file's model (human41's head:
// LFHD, RFHD, LBHD, RBHD): LFHD and RFHD exchanged in frames 3-7, then LBHD
// on a ghost in frames 8-9: runs of 5, 5 and 2 frames, one head run of 7.
TEST(ScoreLabels, WrongRunsPerMarkerAndPerLink) {
  TruthData truth = MakeTruth(10, 4, 2);
  truth.marker_names = {"LFHD", "RFHD", "LBHD", "RBHD"};
  LabelsData labels = eval_test::PerfectLabels(truth);
  for (int f = 3; f < 8; ++f) {
    eval_test::SetLabel(&labels, f, 0, TruePosition(f, 1));
    eval_test::SetLabel(&labels, f, 1, TruePosition(f, 0));
  }
  for (int f : {8, 9}) eval_test::SetLabel(&labels, f, 2, Eigen::Vector3d(9, 9, 9));
  LabelScore s = ScoreLabels(labels, truth, 0.015);
  EXPECT_TRUE(s.link_runs.empty());  // no model in the file
  ASSERT_EQ(s.marker_runs.size(), 3u);
  EXPECT_EQ(s.marker_runs[0].name, "LFHD");
  EXPECT_EQ(s.marker_runs[0].frames, 5);
  EXPECT_EQ(s.marker_runs[0].runs, 1);
  EXPECT_EQ(s.marker_runs[0].max_frames, 5);
  EXPECT_EQ(s.marker_runs[0].max_first, 3);
  EXPECT_EQ(s.marker_runs[2].name, "LBHD");
  EXPECT_EQ(s.marker_runs[2].max_frames, 2);
  EXPECT_EQ(s.marker_runs[2].max_first, 8);
  labels.trial.model_yaml =
      test::ReadTextFile((test::SourceDir() / "models" / "human41.yaml").string());
  s = ScoreLabels(labels, truth, 0.015);
  ASSERT_EQ(s.link_runs.size(), 1u);
  EXPECT_EQ(s.link_runs[0].name, "head");
  EXPECT_EQ(s.link_runs[0].frames, 7);
  EXPECT_EQ(s.link_runs[0].max_frames, 7);
  EXPECT_EQ(s.link_runs[0].max_first, 3);
  const std::string table = FormatTable(s);
  EXPECT_NE(table.find("longest wrong runs by link: head 7 (from 3)"), std::string::npos) << table;
}

TEST(ScoreLabels, RunsEndAtTheFirstFrameThatIsNotWrong) {
  const TruthData truth = MakeTruth(6, 2, 2);
  LabelsData labels = eval_test::PerfectLabels(truth);
  // Marker 0 wrong in frames 0, 1 (run of 2) and 3 (run of 1); run at the
  // end of the trial: marker 1 wrong in frames 4, 5.
  for (int f : {0, 1, 3})
    eval_test::SetLabel(&labels, f, 0, TruePosition(f, 0) + Eigen::Vector3d(0, 0, 0.05));
  for (int f : {4, 5}) eval_test::SetLabel(&labels, f, 1, Eigen::Vector3d(9, 9, 9));
  const LabelScore s = ScoreLabels(labels, truth, 0.015);
  EXPECT_EQ(s.wrong, 5);
  EXPECT_EQ(s.swaps, 3);
  EXPECT_EQ(s.swap_max_frames, 2);
  EXPECT_DOUBLE_EQ(s.swap_mean_frames, 5.0 / 3);
}

TEST(ScoreLabels, UnlabeledUnseenAndGate) {
  // Marker 2 is not reconstructable in frame 1 (one camera).
  const TruthData truth =
      MakeTruth(3, 3, 2, [](int f, int c, int m) { return !(f == 1 && m == 2 && c == 1); });
  LabelsData labels = eval_test::PerfectLabels(truth);
  eval_test::SetLabel(&labels, 0, 0, Eigen::Vector3d(kNaN, kNaN, kNaN));  // unlabeled
  eval_test::SetLabel(&labels, 1, 2, Eigen::Vector3d(7, 7, 7));           // labeled while unseen
  eval_test::SetLabel(&labels, 2, 1, TruePosition(2, 1) + Eigen::Vector3d(0.006, 0, 0.008));
  LabelScore s = ScoreLabels(labels, truth, 0.015);
  EXPECT_EQ(s.marker_frames, 8);
  EXPECT_EQ(s.unlabeled, 1);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_EQ(s.wrong_unseen, 1);
  EXPECT_EQ(s.correct, 7);
  EXPECT_DOUBLE_EQ(s.correct_rate, 7.0 / 8);
  EXPECT_NEAR(s.max_mm, 10.0, 1e-9);
  EXPECT_NEAR(s.rms_mm, std::sqrt(100.0 / 7), 1e-9);
  // A 5 mm gate makes the 10 mm label wrong.
  s = ScoreLabels(labels, truth, 0.005);
  EXPECT_EQ(s.correct, 6);
  EXPECT_EQ(s.wrong, 1);
  EXPECT_EQ(s.swaps, 1);
}

TEST(ScoreLabels, CorrectRateWithPointLeavesOutMarkersWithoutAPoint) {
  const TruthData truth = MakeTruth(2, 3, 2);
  LabelsData labels = eval_test::PerfectLabels(truth);
  const Eigen::Vector3d nan(kNaN, kNaN, kNaN);
  // Frame 0: marker 1 unlabeled and no point near it (its blobs merged).
  eval_test::SetLabel(&labels, 0, 1, nan);
  // Frame 1: marker 0 unlabeled although a point lies 5 mm from it; marker 2
  // only predicted (no point), 3 mm off.
  eval_test::SetLabel(&labels, 1, 0, nan);
  labels.unlabeled_position.push_back(TruePosition(1, 0) + Eigen::Vector3d(0.005, 0, 0));
  labels.unlabeled_offsets[2] = 1;
  eval_test::SetLabel(&labels, 1, 2, TruePosition(1, 2) + Eigen::Vector3d(0, 0.003, 0));
  labels.flags[labels.Slot(1, 2)] = kLabelPredicted;
  const LabelScore s = ScoreLabels(labels, truth, 0.015);
  EXPECT_EQ(s.marker_frames, 6);
  EXPECT_EQ(s.correct, 4);
  EXPECT_EQ(s.unlabeled, 2);
  EXPECT_DOUBLE_EQ(s.correct_rate, 4.0 / 6);
  EXPECT_EQ(s.marker_frames_with_point, 4);
  EXPECT_EQ(s.correct_with_point, 3);
  EXPECT_DOUBLE_EQ(s.correct_rate_with_point, 3.0 / 4);
}

TEST(ScoreLabels, MarkersAreMatchedByName) {
  const TruthData truth = MakeTruth(4, 3, 2);
  LabelsData labels = eval_test::PerfectLabels(truth);
  // Reverse the file's marker order (names and columns together).
  LabelsData reversed = labels;
  reversed.marker_names = {"M2", "M1", "M0"};
  for (int f = 0; f < 4; ++f) {
    for (int m = 0; m < 3; ++m) eval_test::SetLabel(&reversed, f, m, labels.Position(f, 2 - m));
  }
  EXPECT_EQ(ScoreLabels(reversed, truth, 0.015).correct_rate, 1.0);

  // A file without marker M1: its marker-frames are unlabeled.
  LabelsData fewer = eval_test::PerfectLabels(truth);
  fewer.marker_names = {"M0", "M2"};
  fewer.position.clear();
  for (int f = 0; f < 4; ++f) {
    for (int m : {0, 2}) {
      const Eigen::Vector3d p = TruePosition(f, m);
      fewer.position.insert(fewer.position.end(), {p.x(), p.y(), p.z()});
    }
  }
  const LabelScore s = ScoreLabels(fewer, truth, 0.015);
  EXPECT_EQ(s.absent_markers, 1);
  EXPECT_EQ(s.unlabeled, 4);
  EXPECT_EQ(s.correct, 8);

  reversed.marker_names[1] = "RASI";
  const InputError e = ExpectInputError([&] { ScoreLabels(reversed, truth, 0.015); });
  EXPECT_CONTAINS(e.what(), "marker 'RASI' is not among the truth's markers");
}

// ---------------------------------------------------------------- labels vs labels

TEST(CompareLabels, SameFileAgreesCompletely) {
  const LabelsData a = eval_test::PerfectLabels(MakeTruth(5, 3, 2));
  const LabelAgreement r = CompareLabels(a, a, 0.015);
  EXPECT_EQ(r.marker_frames, 15);
  EXPECT_EQ(r.agree, 15);
  EXPECT_EQ(r.agree_rate, 1.0);
  EXPECT_EQ(r.rms_mm, 0.0);
}

TEST(CompareLabels, CountsDifferencesAndOneSidedLabels) {
  const TruthData truth = MakeTruth(5, 3, 2);
  const LabelsData a = eval_test::PerfectLabels(truth);
  LabelsData b = a;
  // Marker order differs in B; one label 20 mm away, one 9 mm (within 15),
  // one missing in B, one only in B (missing in A).
  b.marker_names = {"M1", "M0", "M2"};
  for (int f = 0; f < 5; ++f) {
    eval_test::SetLabel(&b, f, 0, a.Position(f, 1));
    eval_test::SetLabel(&b, f, 1, a.Position(f, 0));
  }
  eval_test::SetLabel(&b, 0, 2, a.Position(0, 2) + Eigen::Vector3d(0, 0.020, 0));
  eval_test::SetLabel(&b, 1, 2, a.Position(1, 2) + Eigen::Vector3d(0, 0, 0.009));
  eval_test::SetLabel(&b, 2, 2, Eigen::Vector3d(kNaN, kNaN, kNaN));
  LabelsData a2 = a;
  eval_test::SetLabel(&a2, 3, 2, Eigen::Vector3d(kNaN, kNaN, kNaN));
  const LabelAgreement r = CompareLabels(a2, b, 0.015);
  EXPECT_EQ(r.marker_frames, 15);
  EXPECT_EQ(r.differ, 1);
  EXPECT_EQ(r.only_a, 1);
  EXPECT_EQ(r.only_b, 1);
  EXPECT_EQ(r.agree, 12);
  EXPECT_DOUBLE_EQ(r.agree_rate, 12.0 / 15);
  EXPECT_NEAR(r.max_mm, 9.0, 1e-9);
}

TEST(CompareLabels, DifferentMarkersOrFramesAreErrorsNamingTheFile) {
  const LabelsData a = eval_test::PerfectLabels(MakeTruth(5, 3, 2));
  LabelsData b = a;
  b.marker_names[2] = "LASI";
  InputError e =
      ExpectInputError([&] { CompareLabels(a, b, 0.015, "a.labels.h5", "b.labels.h5"); });
  EXPECT_EQ(e.file(), "b.labels.h5");
  EXPECT_CONTAINS(e.what(), "has no marker 'M2'");
  const LabelsData shorter = eval_test::PerfectLabels(MakeTruth(4, 3, 2));
  e = ExpectInputError([&] { CompareLabels(a, shorter, 0.015, "a.labels.h5", "b.labels.h5"); });
  EXPECT_CONTAINS(e.what(), "has 4 frames but a.labels.h5 has 5");
  LabelsData shifted = a;
  shifted.trial.frame_index[3] = 30;
  shifted.trial.frame_index[4] = 31;
  e = ExpectInputError([&] { CompareLabels(a, shifted, 0.015, "a.labels.h5", "b.labels.h5"); });
  EXPECT_EQ(e.place(), "/frame_index[3]");
}

// ---------------------------------------------------------------- pose

constexpr char kModelYaml[] = R"(format: mc.model
format_version: 1
name: leg
links:
  - {name: pelvis, joint: free}
  - {name: hip, parent: pelvis, joint: ball, offset: [0, 0.1, -0.1]}
  - {name: knee, parent: hip, joint: hinge, axis: [0, 1, 0], offset: [0, 0, -0.4]}
  - {name: wrist, parent: knee, joint: universal, axis: [1, 0, 0], axis2: [0, 1, 0], offset: [0, 0, -0.4]}
  - {name: slide, parent: knee, joint: slider, axis: [0, 0, 1], offset: [0.1, 0, 0]}
  - {name: toe, parent: knee, joint: fixed, offset: [0.1, 0, -0.4]}
markers:
  - {name: KNE, link: knee, offset: [0.05, 0, 0]}
)";

std::vector<std::string> CoordinateNames(const Model& model) {
  std::vector<std::string> names;
  for (const Dof& d : model.dofs()) names.push_back(d.name);
  return names;
}

struct PoseCase {
  Model model = ParseModelYaml(kModelYaml, "leg.yaml");
  TruthData truth;
  PoseData pose;
};

// A true motion over `frames` frames, the pose file equal to it.
PoseCase MakePoseCase(int frames) {
  PoseCase c;
  const int dof = c.model.num_dof();
  c.truth.num_frames = frames;
  c.truth.coordinate_names = CoordinateNames(c.model);
  for (int f = 0; f < frames; ++f) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(dof);
    q.head<3>() << 0.1 * f, 0.2, 0.9;
    q.segment<3>(3) << 0, 0, 0.1 * f;     // pelvis rotation
    q.segment<3>(6) << 0.2, 0, 0.05 * f;  // hip
    q[9] = 0.3 + 0.01 * f;                // knee
    q[10] = 0.1;                          // wrist a1
    q[11] = -0.2;                         // wrist a2
    q[12] = 0.02;                         // slide d
    c.truth.q.insert(c.truth.q.end(), q.data(), q.data() + dof);
  }
  c.pose.trial = eval_test::MakeTrial(frames);
  c.pose.coordinate_names = c.truth.coordinate_names;
  c.pose.num_frames = frames;
  c.pose.q = c.truth.q;
  c.pose.marker_names = {"KNE"};
  c.pose.residual_rms_m.assign(frames, 0.0f);
  c.pose.residual_max_m.assign(frames, 0.0f);
  c.pose.marker_residual_m.assign(frames, 0.0f);
  c.pose.status.assign(frames, kPoseConverged);
  return c;
}

TEST(ScorePose, TruthAgainstItselfIsPerfect) {
  const PoseCase c = MakePoseCase(4);
  ASSERT_EQ(c.model.num_dof(), 13);
  const PoseScore s = ScorePose(c.pose, c.model, c.truth);
  EXPECT_EQ(s.scored_frames, 4);
  ASSERT_EQ(s.joints.size(), 4u);  // pelvis, hip, knee, wrist (slider and fixed have no angle)
  EXPECT_EQ(s.joints[0].name, "pelvis");
  EXPECT_EQ(s.joints[3].name, "wrist");
  EXPECT_NEAR(s.angle_rms_deg, 0.0, 1e-6);
  EXPECT_NEAR(s.angle_max_deg, 0.0, 1e-6);
  EXPECT_EQ(s.root_rms_mm, 0.0);
  EXPECT_EQ(s.residual_rms_mm, 0.0);
}

TEST(ScorePose, PlantedJointAndRootErrors) {
  PoseCase c = MakePoseCase(4);
  const int dof = c.model.num_dof();
  // Knee 2 degrees off in frames 1 and 3; hip rotation vector 0.1 rad longer
  // about its own axis in frame 2 (same axis: the angle is 0.1 rad); root
  // translated by (3, 4, 0) mm in every frame; the slider moved (no angle).
  const double two_deg = 2.0 * M_PI / 180;
  c.pose.q[1 * dof + 9] += two_deg;
  c.pose.q[3 * dof + 9] -= two_deg;
  {
    Eigen::Map<Eigen::Vector3d> hip(&c.pose.q[2 * dof + 6]);
    hip += 0.1 * hip.normalized();
  }
  for (int f = 0; f < 4; ++f) {
    c.pose.q[f * dof + 0] += 0.003;
    c.pose.q[f * dof + 1] += 0.004;
    c.pose.q[f * dof + 12] += 0.05;
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.pose.residual_rms_m = {0.001f, 0.002f, nan, 0.002f};
  c.pose.residual_max_m = {0.003f, 0.004f, nan, 0.0035f};
  const PoseScore s = ScorePose(c.pose, c.model, c.truth);
  const JointScore& knee = s.joints[2];
  EXPECT_EQ(knee.name, "knee");
  EXPECT_NEAR(knee.max_deg, 2.0, 1e-9);
  EXPECT_NEAR(knee.rms_deg, std::sqrt(2 * 4.0 / 4), 1e-9);
  const double hip_deg = 0.1 * 180 / M_PI;
  EXPECT_NEAR(s.joints[1].max_deg, hip_deg, 1e-9);
  EXPECT_NEAR(s.joints[1].rms_deg, hip_deg / 2, 1e-9);
  EXPECT_NEAR(s.joints[0].max_deg, 0.0, 1e-6);
  EXPECT_NEAR(s.joints[3].max_deg, 0.0, 1e-6);
  EXPECT_NEAR(s.angle_max_deg, hip_deg, 1e-9);
  EXPECT_NEAR(s.angle_rms_deg, std::sqrt((8.0 + hip_deg * hip_deg) / 16), 1e-9);
  EXPECT_NEAR(s.root_rms_mm, 5.0, 1e-9);
  EXPECT_NEAR(s.root_max_mm, 5.0, 1e-9);
  EXPECT_NEAR(s.residual_rms_mm, std::sqrt((1.0 + 4.0 + 4.0) / 3), 1e-4);
  EXPECT_NEAR(s.residual_max_mm, 4.0, 1e-4);
}

TEST(ScorePose, AngleIsThatOfTheRelativeRotation) {
  // Rotations about different axes: the error is the angle of R_trueᵀ·R_est,
  // not the difference of rotation vectors.
  PoseCase c = MakePoseCase(1);
  const int hip = 6;
  c.truth.q[hip] = 0.5;  // about x
  c.truth.q[hip + 1] = 0;
  c.truth.q[hip + 2] = 0;
  c.pose.q = c.truth.q;
  c.pose.q[hip] = 0;  // about y
  c.pose.q[hip + 1] = 0.5;
  const Eigen::Matrix3d r =
      ExpSO3(Eigen::Vector3d(0.5, 0, 0)).transpose() * ExpSO3(Eigen::Vector3d(0, 0.5, 0));
  const double expected = std::acos((r.trace() - 1) / 2) * 180 / M_PI;
  const PoseScore s = ScorePose(c.pose, c.model, c.truth);
  EXPECT_NEAR(s.joints[1].max_deg, expected, 1e-9);
  EXPECT_GT(expected, 40.0);
}

TEST(ScorePose, FailedFramesAreNotScored) {
  PoseCase c = MakePoseCase(3);
  c.pose.q[c.model.num_dof() * 1 + 4] = kNaN;
  c.pose.status[1] = kPoseFailed;
  const PoseScore s = ScorePose(c.pose, c.model, c.truth);
  EXPECT_EQ(s.scored_frames, 2);
  EXPECT_EQ(s.unscored_frames, 1);
  EXPECT_NEAR(s.angle_max_deg, 0.0, 1e-6);
}

TEST(ScorePose, TruthCoordinatesInAnotherOrderAreMatchedByName) {
  PoseCase c = MakePoseCase(2);
  const int dof = c.model.num_dof();
  // The truth lists every coordinate in reverse order (joints and the
  // coordinates within each joint).
  TruthData reversed = c.truth;
  std::reverse(reversed.coordinate_names.begin(), reversed.coordinate_names.end());
  for (int f = 0; f < 2; ++f) {
    std::reverse(reversed.q.begin() + f * dof, reversed.q.begin() + (f + 1) * dof);
  }
  PoseScore s = ScorePose(c.pose, c.model, reversed);
  EXPECT_NEAR(s.angle_max_deg, 0.0, 1e-6);
  EXPECT_EQ(s.root_max_mm, 0.0);
  // And a real difference is still seen through the reordering.
  c.pose.q[dof + 9] += 0.01;
  s = ScorePose(c.pose, c.model, reversed);
  EXPECT_NEAR(s.joints[2].max_deg, 0.01 * 180 / M_PI, 1e-9);
}

TEST(ScorePose, JointsWithOtherCoordinatesAreAClearError) {
  PoseCase c = MakePoseCase(2);
  // The truth's knee is a ball joint.
  TruthData ball = c.truth;
  ball.coordinate_names[9] = "knee.rx";
  ball.coordinate_names.insert(ball.coordinate_names.begin() + 10, {"knee.ry", "knee.rz"});
  const int dof = c.model.num_dof();
  ball.q.clear();
  for (int f = 0; f < 2; ++f) {
    for (int d = 0; d < dof; ++d) {
      ball.q.push_back(c.truth.q[f * dof + d]);
      if (d == 9) ball.q.insert(ball.q.end(), {0.0, 0.0});
    }
  }
  InputError e = ExpectInputError([&] { ScorePose(c.pose, c.model, ball); });
  EXPECT_EQ(e.place(), "/truth/coordinate_names");
  EXPECT_CONTAINS(e.what(),
                  "joint 'knee' has the coordinates [knee.angle] in the pose file but "
                  "[knee.rx, knee.ry, knee.rz] in the truth");

  // A joint the estimate's model lacks.
  TruthData extra = c.truth;
  extra.coordinate_names.push_back("tail.angle");
  extra.q.clear();
  for (int f = 0; f < 2; ++f) {
    extra.q.insert(extra.q.end(), c.truth.q.begin() + f * dof, c.truth.q.begin() + (f + 1) * dof);
    extra.q.push_back(0.0);
  }
  e = ExpectInputError([&] { ScorePose(c.pose, c.model, extra); });
  EXPECT_CONTAINS(e.what(), "joint 'tail'");

  // The file's coordinate names do not fit its own model.
  PoseData renamed = c.pose;
  renamed.coordinate_names[9] = "knee.flex";
  e = ExpectInputError([&] { ScorePose(renamed, c.model, c.truth); });
  EXPECT_EQ(e.place(), "/coordinate_names[9]");
}

// ---------------------------------------------------------------- output

TEST(Report, TableLinesCarryUnits) {
  const TruthData truth = MakeTruth(3, 2, 2);
  const PointScore s = ScorePoints(eval_test::PerfectPoints(truth), truth, 0.015);
  const std::string table = FormatTable(s);
  EXPECT_CONTAINS(table, "points  rms 0.000 mm  max 0.000 mm  missed 0.0 %  ghosts 0.0 %");
  EXPECT_EQ(FormatPercent(0.0004), "0.04 %");
  EXPECT_EQ(FormatPercent(0.25), "25.0 %");
  EXPECT_EQ(FormatNumber(kNaN), "n/a");
}

}  // namespace
}  // namespace mc
