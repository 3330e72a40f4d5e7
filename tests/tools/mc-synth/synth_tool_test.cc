// mc-synth as users run it: the executable, its files and their truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include "formats/calibration/calibration_file.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/frames_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/truth.h"
#include "formats/subject/model_file.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

std::string Synth(const std::string& args) { return test::ToolPath("mc-synth") + " -q " + args; }

struct Trial {
  test::TempDir dir;
  std::string c2d = dir.File("t.c2d.h5");
  std::string m3d = dir.File("t.m3d.h5");
  std::string labels = dir.File("t.labels.h5");
  std::string pose = dir.File("t.pose.h5");
  std::string Outputs() const {
    return " --centroids-out " + c2d + " --points-out " + m3d + " --labels-out " + labels +
           " --pose-out " + pose;
  }
};

TEST(SynthTool, TruthProjectsThroughTheRigToTheTrueCentroids) {
  Trial trial;
  auto run =
      test::RunCommand(Synth("--duration-s 2 --seed 3 --centroid-noise-px 0" + trial.Outputs()));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const CentroidsData c2d = ReadCentroidsFile(trial.c2d);
  const auto truth = ReadTruth(trial.c2d);
  ASSERT_TRUE(truth.has_value());
  const Calibration calibration = ParseCalibrationYaml(c2d.trial.calibration_yaml, trial.c2d);
  ASSERT_EQ(c2d.num_frames(), 60);
  ASSERT_EQ(c2d.num_cameras(), 10);
  ASSERT_EQ(truth->num_markers(), 40);
  int64_t checked = 0, visible = 0;
  for (int64_t f = 0; f < c2d.num_frames(); ++f) {
    for (int c = 0; c < c2d.num_cameras(); ++c) {
      const IndexRange range = truth->Projections(f, c);
      for (int64_t p = range.begin; p < range.end; ++p) {
        const int m = truth->projection_marker[p];
        const double* x = &truth->marker_position[(f * truth->num_markers() + m) * 3];
        Eigen::Vector2d pixel;
        if (!ProjectToPixel(calibration.cameras[c], Eigen::Vector3d(x[0], x[1], x[2]), &pixel)) {
          continue;
        }
        EXPECT_NEAR(pixel.x(), truth->projection_x[p], 1e-3);
        EXPECT_NEAR(pixel.y(), truth->projection_y[p], 1e-3);
        ++checked;
        visible += truth->projection_visible[p];
      }
      // Noise-free: every single-marker blob sits exactly on its projection.
      const IndexRange blobs = c2d.Indices(f, c);
      for (int64_t b = blobs.begin; b < blobs.end; ++b) {
        const int m = truth->centroid_marker[b];
        if (m < 0) continue;
        for (int64_t p = range.begin; p < range.end; ++p) {
          if (truth->projection_marker[p] != m) continue;
          EXPECT_NEAR(c2d.centroids[b].x, truth->projection_x[p], 1e-3);
          EXPECT_NEAR(c2d.centroids[b].y, truth->projection_y[p], 1e-3);
        }
      }
    }
  }
  EXPECT_GT(checked, 20000);
  // Body occlusion hides a good share of the views, but most markers are seen.
  EXPECT_GT(visible, checked / 2);
  EXPECT_LT(visible, checked);
}

TEST(SynthTool, CentroidNoiseAndOracleTriangulationHaveTheConfiguredSize) {
  Trial trial;
  auto run = test::RunCommand(Synth("--duration-s 2 --centroid-noise-px 0.05" + trial.Outputs()));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const CentroidsData c2d = ReadCentroidsFile(trial.c2d);
  const auto truth = ReadTruth(trial.c2d);
  double sum = 0;
  int64_t n = 0;
  for (int64_t f = 0; f < c2d.num_frames(); ++f) {
    for (int c = 0; c < c2d.num_cameras(); ++c) {
      const IndexRange range = truth->Projections(f, c);
      const IndexRange blobs = c2d.Indices(f, c);
      for (int64_t b = blobs.begin; b < blobs.end; ++b) {
        for (int64_t p = range.begin; p < range.end; ++p) {
          if (truth->projection_marker[p] != truth->centroid_marker[b]) continue;
          sum += std::pow(c2d.centroids[b].x - truth->projection_x[p], 2) +
                 std::pow(c2d.centroids[b].y - truth->projection_y[p], 2);
          ++n;
        }
      }
    }
  }
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(std::sqrt(sum / n), 0.05 * std::sqrt(2.0), 0.007);

  // The points are the true markers to a fraction of a millimetre.
  const PointsData m3d = ReadPointsFile(trial.m3d);
  const auto point_truth = ReadTruth(trial.m3d);
  ASSERT_EQ(point_truth->point_marker.size(), static_cast<size_t>(m3d.num_points()));
  double sum3 = 0;
  for (int64_t f = 0; f < m3d.num_frames(); ++f) {
    const IndexRange points = m3d.Points(f);
    for (int64_t i = points.begin; i < points.end; ++i) {
      const int m = point_truth->point_marker[i];
      ASSERT_GE(m, 0);
      const double* x = &point_truth->marker_position[(f * point_truth->num_markers() + m) * 3];
      sum3 += (m3d.position[i] - Eigen::Vector3d(x[0], x[1], x[2])).squaredNorm();
      EXPECT_GE(m3d.Rays(i).size(), 2);
    }
  }
  const double rms_mm = 1000 * std::sqrt(sum3 / m3d.num_points());
  EXPECT_GT(rms_mm, 0.01);
  EXPECT_LT(rms_mm, 0.5);

  // Labels: the true positions of the reconstructed markers; pose: the true q.
  const LabelsData labels = ReadLabelsFile(trial.labels);
  const PoseData pose = ReadPoseFile(trial.pose);
  const auto pose_truth = ReadTruth(trial.pose);
  EXPECT_EQ(pose.q, pose_truth->q);
  int64_t labeled = 0;
  for (size_t i = 0; i < labels.position.size(); ++i) {
    if (std::isnan(labels.position[i])) continue;
    EXPECT_DOUBLE_EQ(labels.position[i], pose_truth->marker_position[i]);
    ++labeled;
  }
  EXPECT_EQ(labeled, 3 * m3d.num_points());
}

TEST(SynthTool, IsReproducibleWithItsSeed) {
  Trial a, b, c;
  ASSERT_EQ(test::RunCommand(Synth("--duration-s 1 --ghosts 0.03 --dropout 0.01" + a.Outputs()))
                .exit_code,
            0);
  ASSERT_EQ(test::RunCommand(
                Synth("--duration-s 1 --ghosts 0.03 --dropout 0.01 --threads 1" + b.Outputs()))
                .exit_code,
            0);
  ASSERT_EQ(
      test::RunCommand(Synth("--duration-s 1 --ghosts 0.03 --dropout 0.01 --seed 9" + c.Outputs()))
          .exit_code,
      0);
  const CentroidsData ca = ReadCentroidsFile(a.c2d), cb = ReadCentroidsFile(b.c2d),
                      cc = ReadCentroidsFile(c.c2d);
  ASSERT_EQ(ca.centroids.size(), cb.centroids.size());
  for (size_t i = 0; i < ca.centroids.size(); ++i) {
    ASSERT_EQ(ca.centroids[i].x, cb.centroids[i].x);
    ASSERT_EQ(ca.centroids[i].y, cb.centroids[i].y);
  }
  EXPECT_EQ(ca.offsets, cb.offsets);
  EXPECT_EQ(ReadPointsFile(a.m3d).position, ReadPointsFile(b.m3d).position);
  EXPECT_NE(ca.offsets, cc.offsets);
}

TEST(SynthTool, RealismKnobsShowInTheOutput) {
  Trial trial;
  auto run =
      test::RunCommand(Synth("--duration-s 2 --ghosts 0.05 --ghost-points 0.05 "
                             "--missing-camera-frames 0.05" +
                             trial.Outputs()));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const CentroidsData c2d = ReadCentroidsFile(trial.c2d);
  const auto truth = ReadTruth(trial.c2d);
  int64_t ghosts = 0, missing = 0;
  for (int32_t m : truth->centroid_marker) ghosts += m == kTruthGhost;
  for (uint8_t s : c2d.status) missing += s == static_cast<uint8_t>(FrameStatus::kMissing);
  // 60 frames x 10 cameras x 40 markers x 5 %: about 1200 ghost blobs, 30 lost camera-frames.
  EXPECT_GT(ghosts, 900);
  EXPECT_LT(ghosts, 1500);
  EXPECT_GT(missing, 10);
  EXPECT_LT(missing, 60);
  for (int64_t f = 0; f < c2d.num_frames(); ++f) {
    for (int c = 0; c < c2d.num_cameras(); ++c) {
      if (c2d.Status(f, c) == FrameStatus::kMissing) {
        EXPECT_TRUE(c2d.Range(f, c).empty());
      }
    }
  }
  const auto point_truth = ReadTruth(trial.m3d);
  int64_t ghost_points = 0;
  for (int32_t m : point_truth->point_marker) ghost_points += m == kTruthGhost;
  EXPECT_GT(ghost_points, 60);  // ~120 expected
  const LabelsData labels = ReadLabelsFile(trial.labels);
  EXPECT_EQ(static_cast<int64_t>(labels.unlabeled_position.size()), ghost_points);
}

// The intensity-weighted centres of the isolated rendered blobs of a
// noise-free trial against the true projections: {RMS, max} error in px.
std::pair<double, double> RenderedCentreErrors(int bit_depth) {
  test::TempDir dir;
  const std::string frames_path = dir.File("t.frames.h5");
  auto run = test::RunCommand(Synth("--duration-s 0.2 --image-noise 0 --bit-depth " +
                                    std::to_string(bit_depth) + " --frames-out " + frames_path));
  EXPECT_EQ(run.exit_code, 0) << run.err;
  FramesReader reader = FramesReader::Open(frames_path);
  const auto truth = ReadTruth(frames_path);
  EXPECT_TRUE(truth.has_value());
  EXPECT_EQ(reader.num_frames(), 6);
  int checked = 0;
  double worst = 0, sum_squared = 0;
  for (int64_t f = 0; f < reader.num_frames(); ++f) {
    for (int c = 0; c < reader.num_cameras(); ++c) {
      const FrameCameraInfo& info = reader.cameras()[c];
      std::vector<uint8_t> bytes(info.image_bytes());
      EXPECT_EQ(reader.ReadImage(f, c, bytes.data()), ImageReadStatus::kOk);
      auto pixel = [&](int x, int y) -> double {
        const size_t i = static_cast<size_t>(y) * info.width + x;
        if (bit_depth == 8) return bytes[i];
        return reinterpret_cast<const uint16_t*>(bytes.data())[i];
      };
      const IndexRange range = truth->Projections(f, c);
      for (int64_t p = range.begin; p < range.end; ++p) {
        if (!truth->projection_visible[p]) continue;
        const Eigen::Vector2d centre(truth->projection_x[p], truth->projection_y[p]);
        // Only isolated blobs: no other visible marker within 24 px, so no
        // other blob reaches into the 21 x 21 window.
        bool isolated = centre.x() > 12 && centre.y() > 12 && centre.x() < info.width - 13 &&
                        centre.y() < info.height - 13;
        for (int64_t o = range.begin; o < range.end && isolated; ++o) {
          if (o != p && truth->projection_visible[o] &&
              (Eigen::Vector2d(truth->projection_x[o], truth->projection_y[o]) - centre).norm() <
                  24) {
            isolated = false;
          }
        }
        if (!isolated) continue;
        double sum = 0, sx = 0, sy = 0;
        for (int y = static_cast<int>(centre.y()) - 10; y <= static_cast<int>(centre.y()) + 10;
             ++y) {
          for (int x = static_cast<int>(centre.x()) - 10; x <= static_cast<int>(centre.x()) + 10;
               ++x) {
            sum += pixel(x, y);
            sx += pixel(x, y) * x;
            sy += pixel(x, y) * y;
          }
        }
        EXPECT_GT(sum, 0) << "no blob rendered at a visible marker";
        const double error = (Eigen::Vector2d(sx / sum, sy / sum) - centre).norm();
        worst = std::max(worst, error);
        sum_squared += error * error;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 500);
  return {std::sqrt(sum_squared / std::max(1, checked)), worst};
}

TEST(SynthTool, RenderedBlobsCentreOnTheTruthWithoutNoise) {
  // 16-bit images: the centre is the truth within 0.01 px (quantisation is
  // negligible there).
  const auto [rms16, max16] = RenderedCentreErrors(16);
  EXPECT_LT(max16, 0.01);
  // 8-bit images: rounding the dim tails of ~2 px blobs moves a centre by up
  // to ~0.01 px; on average far less.
  const auto [rms8, max8] = RenderedCentreErrors(8);
  EXPECT_LT(rms8, 0.005);
  EXPECT_LT(max8, 0.02);
}

// The frames file's images: LZ4 chunks by default (HDF5 filter 32004), deflate
// on request; the same pixels either way.
TEST(SynthTool, WritesLz4FramesByDefaultAndDeflateOnRequest) {
  test::TempDir dir;
  const std::string lz4 = dir.File("lz4.frames.h5"), deflate = dir.File("deflate.frames.h5");
  const std::string args = "--duration-s 0.1 --seed 3 --threads 2 --frames-out ";
  auto run = test::RunCommand(Synth(args + lz4));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = test::RunCommand(Synth(args + deflate + " --frames-compression deflate --deflate-level 3"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const FramesReader a = FramesReader::Open(lz4), b = FramesReader::Open(deflate);
  ASSERT_EQ(a.num_frames(), 3);
  ASSERT_EQ(b.num_frames(), 3);
  ASSERT_EQ(a.num_cameras(), b.num_cameras());
  const std::string images = "/cameras/" + a.cameras()[0].id + "/images";
  EXPECT_EQ(h5::File::Open(lz4).OpenDataset(images).FilterIds(), std::vector<int>{32004});
  EXPECT_EQ(h5::File::Open(deflate).OpenDataset(images).FilterIds(), std::vector<int>{1});
  int64_t lit = 0;
  for (int64_t f = 0; f < a.num_frames(); ++f) {
    for (int c = 0; c < a.num_cameras(); ++c) {
      std::vector<uint8_t> pa(a.cameras()[c].image_bytes()), pb(pa.size());
      ASSERT_EQ(a.ReadImage(f, c, pa.data()), ImageReadStatus::kOk);
      ASSERT_EQ(b.ReadImage(f, c, pb.data()), ImageReadStatus::kOk);
      ASSERT_TRUE(pa == pb) << "frame " << f << " camera " << c;
      lit += std::count_if(pa.begin(), pa.end(), [](uint8_t v) { return v > 50; });
    }
  }
  EXPECT_GT(lit, 100);  // the markers are in the images
  run = test::RunCommand(Synth(args + dir.File("x.frames.h5") + " --frames-compression zstd"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("--frames-compression must be lz4, deflate or none"), std::string::npos)
      << run.err;
}

TEST(SynthTool, DrivesARealBvhClip) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_01.bvh");
  test::TempDir dir;
  const std::string labels_path = dir.File("t.labels.h5");
  const std::string markers = (test::SourceDir() / "models/cmu_bvh.markers40.yaml").string();
  auto run = test::RunCommand(Synth("--model " + shared_path.string() + " --markers " + markers +
                                    " --duration-s 3 --labels-out " + labels_path));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const LabelsData labels = ReadLabelsFile(labels_path);
  EXPECT_EQ(labels.num_frames, 90);  // 3 s resampled from 120 to the rig's 30 fps
  EXPECT_EQ(labels.marker_names.size(), 40u);
  int64_t present = 0;
  for (double v : labels.position) present += !std::isnan(v);
  // Most marker-frames are reconstructable in the 10-camera studio.
  EXPECT_GT(present, 0.8 * labels.position.size());
  const Model model = ParseModelYaml(labels.trial.model_yaml, labels_path);
  EXPECT_EQ(model.num_dof(), 6 + 30 * 3);
  // The clip stands on the floor: its lowest marker touches it (the BVH root's
  // translation is Y-up; the placement shifts it in the Z-up world).
  const std::optional<TruthData> truth = ReadTruth(labels_path);
  ASSERT_TRUE(truth.has_value());
  double lowest = 1e9;
  for (size_t k = 2; k < truth->marker_position.size(); k += 3)
    lowest = std::min(lowest, truth->marker_position[k]);
  EXPECT_NEAR(lowest, 0.007, 1e-6) << "the marker radius (14 mm markers)";
}

// The largest distance (m) by which a truth marker leaves [lo, hi].
double FarthestOutside(const TruthData& truth, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi) {
  double farthest = 0;
  for (size_t k = 0; k + 2 < truth.marker_position.size(); k += 3) {
    const Eigen::Vector3d x(truth.marker_position[k], truth.marker_position[k + 1],
                            truth.marker_position[k + 2]);
    if (!x.allFinite()) continue;
    farthest = std::max(farthest, (lo - x).cwiseMax(x - hi).maxCoeff());
  }
  return farthest;
}

TEST(SynthTool, PlacesAClipInsideTheVolumeOrSaysWhereItLeaves) {
#if defined(__SANITIZE_ADDRESS__)
  // Three runs over the whole clip take ~75 s under the sanitizers; the
  // placement code runs there in DrivesARealBvhClip.
  GTEST_SKIP() << "skipped under the sanitizers (too slow); run in the Release build";
#endif
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_02.bvh");
  test::TempDir dir;
  const std::string markers = (test::SourceDir() / "models/cmu_bvh.markers40.yaml").string();
  const Calibration studio =
      ReadCalibrationFile((test::SourceDir() / "models/studio10.yaml").string());
  const std::string clip = "--model " + shared_path.string() + " --markers " + markers;
  // The whole of 131_02 fits studio10 once its path is centred (the mean
  // root at the centre, the placement of earlier versions, leaves 4 frames
  // 0.14 m beyond y min).
  test::CommandResult run =
      test::RunCommand(Synth(clip + " --duration-s 0 --labels-out " + dir.File("fit.labels.h5")));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.err.find("leaves the capture volume"), std::string::npos) << run.err;
  std::optional<TruthData> truth = ReadTruth(dir.File("fit.labels.h5"));
  ASSERT_TRUE(truth.has_value());
  EXPECT_LE(FarthestOutside(*truth, studio.volume_min, studio.volume_max), 0.0);
  run = test::RunCommand(
      Synth(clip + " --duration-s 0 --placement mean --labels-out " + dir.File("mean.labels.h5")));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("leaves the capture volume"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("frames leave the volume"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("below y min"), std::string::npos) << run.err;
  truth = ReadTruth(dir.File("mean.labels.h5"));
  ASSERT_TRUE(truth.has_value());
  EXPECT_GT(FarthestOutside(*truth, studio.volume_min, studio.volume_max), 0.05);
  // What the placement did goes into the provenance.
  const std::vector<std::string> notes = ReadProvenance(dir.File("mean.labels.h5")).notes;
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_EQ(notes[0].rfind("placement: placed by 'mean'", 0), 0u) << notes[0];
  EXPECT_EQ(notes[1].rfind("warning: the subject leaves the capture volume", 0), 0u) << notes[1];
  EXPECT_EQ(ReadProvenance(dir.File("fit.labels.h5")).notes.size(), 1u);

  // A rig whose volume is too small for the clip: it is centred and the
  // warning says by how much it leaves on which sides.
  Calibration small = studio;
  small.volume_min = Eigen::Vector3d(-0.8, -0.8, 0);
  small.volume_max = Eigen::Vector3d(0.8, 0.8, 2.0);
  const std::string rig = dir.File("small.yaml");
  WriteCalibrationFile(rig, small);
  run = test::RunCommand(Synth(clip + " --duration-s 0 --rig " + rig + " --labels-out " +
                               dir.File("small.labels.h5")));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("placed by 'centre'"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("leaves the capture volume"), std::string::npos) << run.err;
  truth = ReadTruth(dir.File("small.labels.h5"));
  ASSERT_TRUE(truth.has_value());
  // Centred: it leaves by about as much on both sides of the axis it overflows.
  double beyond_min_x = 0, beyond_max_x = 0;
  for (size_t k = 0; k + 2 < truth->marker_position.size(); k += 3) {
    beyond_min_x = std::max(beyond_min_x, small.volume_min.x() - truth->marker_position[k]);
    beyond_max_x = std::max(beyond_max_x, truth->marker_position[k] - small.volume_max.x());
  }
  EXPECT_NEAR(beyond_min_x, beyond_max_x, 1e-6);
  auto bad = test::RunCommand(Synth(clip + " --placement middle --labels-out " + dir.File("x.h5")));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--placement must be fit, centre, mean or none"), std::string::npos)
      << bad.err;
}

TEST(SynthTool, DrivesHuman41WithARetargetedBvhClip) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_02.bvh");
  test::TempDir dir;
  const std::string labels_path = dir.File("t.labels.h5");
  const std::string map = (test::SourceDir() / "models/cmu_bvh_to_human41.retarget.yaml").string();
  auto run =
      test::RunCommand(Synth("--model human41 --motion-bvh " + shared_path.string() +
                             " --retarget " + map + " --duration-s 2 --labels-out " + labels_path));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const LabelsData labels = ReadLabelsFile(labels_path);
  EXPECT_EQ(labels.num_frames, 60);
  EXPECT_EQ(ParseModelYaml(labels.trial.model_yaml, labels_path).name, "human41");
  auto alone = test::RunCommand(Synth("--model human41 --motion-bvh " + shared_path.string() +
                                      " --labels-out " + dir.File("x.labels.h5")));
  EXPECT_EQ(alone.exit_code, 2);
  EXPECT_NE(alone.err.find("--motion-bvh and --retarget go together"), std::string::npos)
      << alone.err;
  EXPECT_FALSE(std::filesystem::exists(dir.File("x.labels.h5")));
}

TEST(SynthTool, BadInputIsAClearErrorAndLeavesNoOutput) {
  test::TempDir dir;
  const std::string out = dir.File("t.c2d.h5");
  auto missing_model =
      test::RunCommand(Synth("--model /nonexistent/m.yaml --centroids-out " + out));
  EXPECT_EQ(missing_model.exit_code, 1);
  EXPECT_NE(missing_model.err.find("/nonexistent/m.yaml"), std::string::npos) << missing_model.err;
  auto no_output = test::RunCommand(Synth("--duration-s 1"));
  EXPECT_EQ(no_output.exit_code, 2);
  EXPECT_NE(no_output.err.find("no output"), std::string::npos) << no_output.err;
  auto bad_option = test::RunCommand(Synth("--dropout 1.5 --centroids-out " + out));
  EXPECT_EQ(bad_option.exit_code, 2);
  EXPECT_NE(bad_option.err.find("dropout_rate"), std::string::npos) << bad_option.err;
  auto bad_motion = test::RunCommand(Synth("--motion fly --centroids-out " + out));
  EXPECT_EQ(bad_motion.exit_code, 2);
  auto bad_dir =
      test::RunCommand(Synth("--duration-s 1 --centroids-out /nonexistent-dir/t.c2d.h5"));
  EXPECT_EQ(bad_dir.exit_code, 1);
  EXPECT_NE(bad_dir.err.find("does not exist"), std::string::npos) << bad_dir.err;
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace mc
