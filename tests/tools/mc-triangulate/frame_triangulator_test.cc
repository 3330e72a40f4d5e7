// The per-frame core: exactness without noise, the refinement's optimum, one
// use per centroid, minimum cameras, the volume, duplicate and merged blobs,
// missing cameras, the two pair searches, the undistortion table, centroids
// undistorted beforehand, virtual markers replayed from an earlier pass.

#include "tools/mc-triangulate/frame_triangulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "tests/tools/mc-triangulate/frame_test_data.h"

namespace mc {
namespace {

using test::ProjectPoints;
using test::RandomPoints;
using test::SyntheticFrame;

// The same points, rays and residuals to the bit, and the same points found
// outside the volume.
void ExpectSameBits(const FramePoints& a, const FramePoints& b) {
  EXPECT_EQ(a.counts.rays, b.counts.rays);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_EQ(a.points[i].position, b.points[i].position);
    EXPECT_EQ(a.points[i].residual_px, b.points[i].residual_px);
    EXPECT_EQ(a.points[i].ray_count, b.points[i].ray_count);
  }
  ASSERT_EQ(a.rays.size(), b.rays.size());
  for (size_t i = 0; i < a.rays.size(); ++i) {
    EXPECT_EQ(a.rays[i].camera, b.rays[i].camera);
    EXPECT_EQ(a.rays[i].centroid, b.rays[i].centroid);
    EXPECT_EQ(a.rays[i].residual_px, b.rays[i].residual_px);
  }
  ASSERT_EQ(a.outside.size(), b.outside.size());
  for (size_t i = 0; i < a.outside.size(); ++i) EXPECT_EQ(a.outside[i], b.outside[i]);
}

class FrameTriangulatorTest : public ::testing::Test {
 protected:
  FramePoints Run(const SyntheticFrame& frame, const TriangulationParams& params) {
    const TriangulationRig rig(calibration_.cameras, params);
    FramePoints out;
    TriangulateFrame(rig, frame.spans, &workspace_, &out);
    return out;
  }

  Calibration calibration_ = test::Studio10();
  TriangulationWorkspace workspace_;
};

TEST_F(FrameTriangulatorTest, NoiseFreePointsAreExactAndTracedToTheirBlobs) {
  const std::vector<Eigen::Vector3d> points = RandomPoints(calibration_, 30, 1);
  const SyntheticFrame frame = ProjectPoints(calibration_, points, 0.0, 2);
  const FramePoints out = Run(frame, test::VolumeParams(calibration_));
  ASSERT_EQ(out.points.size(), points.size());
  std::set<int> found;
  for (const TriangulatedPoint& p : out.points) {
    const int m = test::MarkerOf(out, p, frame);
    ASSERT_GE(m, 0) << "a point mixes blobs of several markers";
    found.insert(m);
    EXPECT_LT((p.position - points[m]).norm(), 1e-6);
    EXPECT_LT(p.residual_px, 1e-4);  // the centroids are floats
    EXPECT_LT(p.ray_distance_m, 1e-6);
    // Every camera saw every marker: all ten blobs, one per camera.
    EXPECT_EQ(p.ray_count, 10);
    std::set<int> cameras;
    for (int r = p.ray_begin; r < p.ray_begin + p.ray_count; ++r) {
      cameras.insert(out.rays[r].camera);
    }
    EXPECT_EQ(cameras.size(), 10u);
  }
  EXPECT_EQ(found.size(), points.size());
  EXPECT_EQ(out.counts.points, 30);
  EXPECT_EQ(out.counts.ghosts_dropped, 0);
}

TEST_F(FrameTriangulatorTest, RefinementReachesTheLeastSquaresReprojectionOptimum) {
  const TriangulationRig rig(calibration_.cameras, test::VolumeParams(calibration_));
  const Eigen::Vector3d truth(0.3, -0.4, 1.2);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0, 0.3);
  std::vector<RayObservation> rays;
  std::vector<Eigen::Vector2d> pixels;
  for (int c : {0, 2, 3, 5, 8}) {
    Eigen::Vector2d pixel;
    ASSERT_TRUE(ProjectToPixel(calibration_.cameras[c], truth, &pixel));
    pixel += Eigen::Vector2d(noise(rng), noise(rng));
    RayObservation ray;
    ASSERT_TRUE(rig.MakeRay(c, pixel.x(), pixel.y(), 1.0, c, &ray));
    rays.push_back(ray);
    pixels.push_back(pixel);
  }
  std::vector<const RayObservation*> pointers;
  for (const RayObservation& r : rays) pointers.push_back(&r);
  Eigen::Vector3d x = truth + Eigen::Vector3d(0.004, -0.003, 0.002);  // a virtual marker's error
  std::vector<double> residual(rays.size()), distance(rays.size());
  ASSERT_TRUE(RefinePoint(rig, pointers.data(), static_cast<int>(rays.size()), &x, residual.data(),
                          distance.data()));
  // The exact reprojection errors (ProjectToPixel) and their sum of squares.
  const auto cost = [&](const Eigen::Vector3d& p) {
    double sum = 0;
    for (size_t k = 0; k < rays.size(); ++k) {
      Eigen::Vector2d pixel;
      EXPECT_TRUE(ProjectToPixel(calibration_.cameras[rays[k].camera], p, &pixel));
      sum += (pixel - pixels[k]).squaredNorm();
    }
    return sum;
  };
  for (size_t k = 0; k < rays.size(); ++k) {
    Eigen::Vector2d pixel;
    ASSERT_TRUE(ProjectToPixel(calibration_.cameras[rays[k].camera], x, &pixel));
    // Linearized at the centroid: equal to second order in a 0.3 px error.
    EXPECT_NEAR(residual[k], (pixel - pixels[k]).norm(), 1e-5);
    Ray line;
    line.origin = calibration_.cameras[rays[k].camera].CenterInWorld();
    line.direction = rays[k].direction;
    EXPECT_NEAR(distance[k], DistanceToRay(line, x), 1e-12);
  }
  // The exact cost's gradient vanishes there (central differences) ...
  const double h = 1e-6;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(axis);
    const double slope = (cost(x + step) - cost(x - step)) / (2 * h);  // px^2 / m
    EXPECT_LT(std::abs(slope),
              1e-3 * (cost(x + 1e-3 * Eigen::Vector3d::Unit(axis)) - cost(x)) / 1e-3)
        << "axis " << axis;
  }
  // ... and every nearby point costs more.
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      EXPECT_GT(cost(x + sign * 1e-5 * Eigen::Vector3d::Unit(axis)), cost(x));
    }
  }
  EXPECT_LT((x - truth).norm(), 0.003);
}

TEST_F(FrameTriangulatorTest, RefinementRefusesParallelRays) {
  const TriangulationRig rig(calibration_.cameras, test::VolumeParams(calibration_));
  RayObservation ray;
  ASSERT_TRUE(rig.MakeRay(0, 500, 500, 1.0, 0, &ray));
  const RayObservation* twice[] = {&ray, &ray};
  Eigen::Vector3d x = rig.camera(0).center + 3.0 * ray.direction;
  EXPECT_FALSE(RefinePoint(rig, twice, 2, &x));
  EXPECT_FALSE(RefinePoint(rig, twice, 1, &x));
}

TEST_F(FrameTriangulatorTest, EveryCentroidServesAtMostOnePoint) {
  // Crowded: 200 markers, each view kept with probability 0.7.
  const std::vector<Eigen::Vector3d> points = RandomPoints(calibration_, 200, 4);
  std::mt19937_64 rng(5);
  std::vector<std::vector<bool>> keep(200, std::vector<bool>(10));
  std::uniform_real_distribution<double> uniform(0, 1);
  for (auto& row : keep) {
    for (size_t c = 0; c < row.size(); ++c) row[c] = uniform(rng) < 0.7;
  }
  const SyntheticFrame frame =
      ProjectPoints(calibration_, points, 0.05, 6, [&](int m, int c) { return keep[m][c]; });
  TriangulationParams params = test::VolumeParams(calibration_);
  params.camera_max_residual_px.assign(10, 0.2);
  const FramePoints out = Run(frame, params);
  std::set<std::pair<int, int>> used;
  int correct = 0;
  for (const TriangulatedPoint& p : out.points) {
    for (int r = p.ray_begin; r < p.ray_begin + p.ray_count; ++r) {
      EXPECT_TRUE(used.emplace(out.rays[r].camera, out.rays[r].centroid).second)
          << "camera " << out.rays[r].camera << " centroid " << out.rays[r].centroid;
    }
    const int m = test::MarkerOf(out, p, frame);
    correct += m >= 0 && (p.position - points[m]).norm() < 0.002;
  }
  // Markers seen by two or more cameras.
  int seen = 0;
  for (const auto& row : keep) seen += std::count(row.begin(), row.end(), true) >= 2;
  EXPECT_GE(correct, seen - 2);
  EXPECT_LE(static_cast<int>(out.points.size()), correct + 1);
}

TEST_F(FrameTriangulatorTest, MinCamerasDecidesWhetherATwoCameraMarkerCounts) {
  const std::vector<Eigen::Vector3d> points = {{0.2, 0.1, 1.0}, {-0.5, 0.6, 1.4}, {0.8, -0.7, 0.5}};
  // Marker 0 everywhere, marker 1 in cameras 0 and 3 only, marker 2 in camera 5 only.
  const auto visible = [](int m, int c) {
    return m == 0 || (m == 1 && (c == 0 || c == 3)) || (m == 2 && c == 5);
  };
  const SyntheticFrame frame = ProjectPoints(calibration_, points, 0.02, 7, visible);
  TriangulationParams params = test::VolumeParams(calibration_);
  FramePoints out = Run(frame, params);
  ASSERT_EQ(out.points.size(), 2u);
  std::set<int> found;
  for (const TriangulatedPoint& p : out.points) found.insert(test::MarkerOf(out, p, frame));
  EXPECT_EQ(found, (std::set<int>{0, 1}));
  params.min_cameras = 3;
  out = Run(frame, params);
  ASSERT_EQ(out.points.size(), 1u);
  EXPECT_EQ(test::MarkerOf(out, out.points[0], frame), 0);
}

TEST_F(FrameTriangulatorTest, PointsOutsideTheVolumeAreDropped) {
  // Above the volume's top (z = 2 m), still in front of every camera.
  const std::vector<Eigen::Vector3d> points = {{0.0, 0.0, 1.0}, {0.3, 0.2, 2.4}};
  const SyntheticFrame frame = ProjectPoints(calibration_, points, 0.0, 8);
  FramePoints out = Run(frame, test::VolumeParams(calibration_));
  ASSERT_EQ(out.points.size(), 1u);
  EXPECT_EQ(test::MarkerOf(out, out.points[0], frame), 0);
  TriangulationParams open;  // no volume
  out = Run(frame, open);
  ASSERT_EQ(out.points.size(), 2u);
  EXPECT_EQ(out.counts.outside_volume, 0);  // no volume drops nothing
  EXPECT_TRUE(out.outside.empty());
  TriangulationParams tall = test::VolumeParams(calibration_);
  tall.volume_max.z() = 2.2;  // the point is 0.2 m above this one: its rays miss it
  TriangulationParams ceiling = test::VolumeParams(calibration_);
  ceiling.volume_max.z() = 2.398;  // rays pass within the tolerance, the point is outside
  for (const TriangulationParams& params : {test::VolumeParams(calibration_), tall, ceiling}) {
    out = Run(frame, params);
    ASSERT_EQ(out.points.size(), 1u);
    EXPECT_EQ(test::MarkerOf(out, out.points[0], frame), 0);
    // The dropped point is counted, and where it lay is known.
    ASSERT_EQ(out.counts.outside_volume, 1) << params.volume_max.z();
    ASSERT_EQ(out.outside.size(), 1u);
    EXPECT_LT((out.outside[0] - points[1]).norm(), 1e-6);
  }
}

TEST_F(FrameTriangulatorTest, PointsInsideTheVolumeDoNotDependOnTheSearchOutsideIt) {
  // Two markers inside, one outside seen by every camera: the points written
  // are those a triangulation of the inside markers alone gives.
  const std::vector<Eigen::Vector3d> inside = {{0.0, 0.0, 1.0}, {0.2, -0.1, 1.3}};
  std::vector<Eigen::Vector3d> all = inside;
  all.push_back({0.4, 0.1, 2.5});
  const FramePoints alone =
      Run(ProjectPoints(calibration_, inside, 0.0, 8), test::VolumeParams(calibration_));
  const FramePoints with =
      Run(ProjectPoints(calibration_, all, 0.0, 8), test::VolumeParams(calibration_));
  ASSERT_EQ(alone.points.size(), 2u);
  ASSERT_EQ(with.points.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT((alone.points[k].position - with.points[k].position).norm(), 1e-4);
  }
  EXPECT_EQ(alone.counts.outside_volume, 0);
  EXPECT_EQ(with.counts.outside_volume, 1);
}

TEST_F(FrameTriangulatorTest, ADuplicateBlobBesideAMarkerStaysUnused) {
  const std::vector<Eigen::Vector3d> points = {{0.1, -0.2, 1.1}};
  SyntheticFrame frame = ProjectPoints(calibration_, points, 0.0, 9);
  // A reflection 0.6 px beside the marker's blob in camera 4.
  const Centroid blob = frame.blobs[4][0];
  frame.AddBlob(4, Eigen::Vector2d(blob.x + 0.6, blob.y), 1.0, -1);
  frame.Finish();
  const FramePoints out = Run(frame, test::VolumeParams(calibration_));
  ASSERT_EQ(out.points.size(), 1u);
  EXPECT_EQ(out.points[0].ray_count, 10);
  EXPECT_EQ(test::MarkerOf(out, out.points[0], frame), 0);  // the true blob, not the reflection
  EXPECT_LT((out.points[0].position - points[0]).norm(), 1e-6);
}

TEST_F(FrameTriangulatorTest, MergedBlobsMakeNoGhostBetweenTwoMarkers) {
  // Two markers 20 mm apart; in cameras 1 and 6 their blobs merge into one
  // at the mean position. The two merged rays meet near the markers'
  // midpoint, a consistent but false point: the ghost test drops it.
  const Eigen::Vector3d a(0.2, 0.1, 1.0);
  const Eigen::Vector3d b = a + Eigen::Vector3d(0.0, 0.0, 0.02);
  const std::vector<Eigen::Vector3d> points = {a, b};
  const auto visible = [](int, int c) { return c != 1 && c != 6; };
  SyntheticFrame frame = ProjectPoints(calibration_, points, 0.0, 10, visible);
  for (int c : {1, 6}) {
    Eigen::Vector2d pa, pb;
    ASSERT_TRUE(ProjectToPixel(calibration_.cameras[c], a, &pa));
    ASSERT_TRUE(ProjectToPixel(calibration_.cameras[c], b, &pb));
    const double depth = (calibration_.cameras[c].camera_from_world() * a).z();
    const double radius = calibration_.cameras[c].intrinsics.fx * 0.007 / depth;
    frame.AddBlob(c, 0.5 * (pa + pb), std::sqrt(2.0) * radius, -1);
  }
  frame.Finish();
  const FramePoints out = Run(frame, test::VolumeParams(calibration_));
  ASSERT_EQ(out.points.size(), 2u);
  EXPECT_EQ(out.counts.ghosts_dropped, 1);
  for (const TriangulatedPoint& p : out.points) {
    const int m = test::MarkerOf(out, p, frame);
    ASSERT_GE(m, 0);
    EXPECT_LT((p.position - points[m]).norm(), 1e-6);
    EXPECT_EQ(p.ray_count, 8);
  }
}

TEST_F(FrameTriangulatorTest, AMissingCameraContributesNothing) {
  const std::vector<Eigen::Vector3d> points = RandomPoints(calibration_, 20, 11);
  SyntheticFrame frame = ProjectPoints(calibration_, points, 0.05, 12);
  frame.blobs[2].clear();
  frame.marker[2].clear();
  frame.Finish();
  const FramePoints out = Run(frame, test::VolumeParams(calibration_));
  EXPECT_EQ(out.points.size(), 20u);
  for (const RayRef& ray : out.rays) EXPECT_NE(ray.camera, 2);
  for (const TriangulatedPoint& p : out.points) EXPECT_EQ(p.ray_count, 9);
}

TEST_F(FrameTriangulatorTest, EpipolarSearchFindsWhatBruteForceFinds) {
  TriangulationParams fast = test::VolumeParams(calibration_);
  fast.camera_max_residual_px.assign(10, 0.2);
  TriangulationParams brute = fast;
  brute.pair_search = PairSearch::kBruteForce;
  int64_t fast_tests = 0, brute_tests = 0, compared = 0;
  for (int trial = 0; trial < 5; ++trial) {
    const std::vector<Eigen::Vector3d> points = RandomPoints(calibration_, 120, 20 + trial);
    std::mt19937_64 rng(30 + trial);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::vector<std::vector<bool>> keep(points.size(), std::vector<bool>(10));
    for (auto& row : keep) {
      for (size_t c = 0; c < row.size(); ++c) row[c] = uniform(rng) < 0.6;
    }
    const SyntheticFrame frame = ProjectPoints(calibration_, points, 0.05, 40 + trial,
                                               [&](int m, int c) { return keep[m][c]; });
    const FramePoints a = Run(frame, fast);
    const FramePoints b = Run(frame, brute);
    fast_tests += a.counts.pair_tests;
    brute_tests += b.counts.pair_tests;
    // The same points (same rays, same positions), whatever their order.
    ASSERT_EQ(a.points.size(), b.points.size());
    const auto key = [](const FramePoints& out, const TriangulatedPoint& p) {
      std::set<std::pair<int, int>> rays;
      for (int r = p.ray_begin; r < p.ray_begin + p.ray_count; ++r) {
        rays.emplace(out.rays[r].camera, out.rays[r].centroid);
      }
      return rays;
    };
    for (const TriangulatedPoint& p : a.points) {
      bool matched = false;
      for (const TriangulatedPoint& q : b.points) {
        if (key(a, p) != key(b, q)) continue;
        EXPECT_LT((p.position - q.position).norm(), 1e-9);
        matched = true;
      }
      EXPECT_TRUE(matched);
      if (!matched) {
        std::string text;
        for (int r = p.ray_begin; r < p.ray_begin + p.ray_count; ++r) {
          text += " " + std::to_string(a.rays[r].camera) + ":" +
                  std::to_string(a.rays[r].centroid) + "(m" +
                  std::to_string(frame.marker[a.rays[r].camera][a.rays[r].centroid]) + ")";
        }
        ADD_FAILURE() << "epipolar point" << text << " res " << p.residual_px;
        for (const TriangulatedPoint& q : b.points) {
          for (int r = q.ray_begin; r < q.ray_begin + q.ray_count; ++r) {
            if (key(a, p).count({b.rays[r].camera, b.rays[r].centroid})) {
              std::string t2;
              for (int r2 = q.ray_begin; r2 < q.ray_begin + q.ray_count; ++r2)
                t2 += " " + std::to_string(b.rays[r2].camera) + ":" +
                      std::to_string(b.rays[r2].centroid) + "(m" +
                      std::to_string(frame.marker[b.rays[r2].camera][b.rays[r2].centroid]) + ")";
              ADD_FAILURE() << "brute point" << t2 << " res " << q.residual_px;
              break;
            }
          }
        }
      }
      ++compared;
    }
  }
  EXPECT_GT(compared, 500);
  EXPECT_LT(fast_tests * 50, brute_tests);  // and with far fewer pair tests
}

TEST_F(FrameTriangulatorTest, UndistortionTableAgreesWithNewtonUndistortion) {
  const TriangulationRig rig(calibration_.cameras, TriangulationParams());
  std::mt19937_64 rng(13);
  for (int c = 0; c < rig.num_cameras(); ++c) {
    const Camera& camera = calibration_.cameras[c];
    ASSERT_TRUE(camera.intrinsics.HasDistortion());
    std::uniform_real_distribution<double> x(-0.5, camera.width - 0.5),
        y(-0.5, camera.height - 0.5);
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector2d pixel(x(rng), y(rng));
      RayObservation ray;
      ASSERT_TRUE(rig.MakeRay(c, pixel.x(), pixel.y(), 1.0, i, &ray));
      const CameraIntrinsics& k = camera.intrinsics;
      Eigen::Vector2d expected;
      ASSERT_TRUE(Undistort(
          k, Eigen::Vector2d((pixel.x() - k.cx) / k.fx, (pixel.y() - k.cy) / k.fy), &expected));
      EXPECT_LT((ray.normalized - expected).norm(), 1e-12);
      // The direction is the camera ray through the pixel.
      Ray reference;
      ASSERT_TRUE(PixelToRay(camera, pixel, &reference));
      EXPECT_LT((ray.direction - reference.direction).norm(), 1e-12);
      // pixel_from_normalized is d pixel / d normalized (central differences).
      const double h = 1e-7;
      for (int axis = 0; axis < 2; ++axis) {
        const Eigen::Vector2d step = h * Eigen::Vector2d::Unit(axis);
        const Eigen::Vector2d numeric =
            Eigen::Vector2d(k.fx, k.fy).asDiagonal() *
            ((Distort(k, expected + step) - Distort(k, expected - step)) / (2 * h));
        EXPECT_LT((ray.pixel_from_normalized.col(axis) - numeric).norm(), 1e-4);
      }
    }
  }
}

TEST_F(FrameTriangulatorTest, RaysThatMissTheVolumeAreNotMade) {
  const TriangulationRig rig(calibration_.cameras, test::VolumeParams(calibration_));
  // Camera 0 looks at the volume; a ray through its top-left corner pixel
  // passes above it (the rig keeps the volume inside every image, with margin).
  RayObservation ray;
  int made = 0;
  for (double x : {0.0, 1023.0}) {
    for (double y : {0.0, 1023.0}) made += rig.MakeRay(0, x, y, 1.0, 0, &ray);
  }
  EXPECT_LT(made, 4);
  EXPECT_TRUE(rig.MakeRay(0, 512, 512, 1.0, 0, &ray));
  EXPECT_GT(ray.exit_m, ray.entry_m);
  EXPECT_FALSE(rig.MakeRay(0, std::nan(""), 512, 1.0, 0, &ray));
}

TEST_F(FrameTriangulatorTest, TheSameFrameGivesTheSamePoints) {
  const std::vector<Eigen::Vector3d> points = RandomPoints(calibration_, 60, 14);
  const SyntheticFrame frame = ProjectPoints(calibration_, points, 0.05, 15);
  const TriangulationRig rig(calibration_.cameras, test::VolumeParams(calibration_));
  FramePoints first, again;
  TriangulateFrame(rig, frame.spans, &workspace_, &first);
  TriangulationWorkspace other;
  TriangulateFrame(rig, frame.spans, &other, &again);
  ExpectSameBits(first, again);
}

TEST_F(FrameTriangulatorTest, CentroidsUndistortedBeforehandGiveTheSameBits) {
  // What mc-triangulate's two passes share: the same points, rays and
  // residuals, and the same points found outside the volume (the search
  // farther out makes its rays unclipped from the same undistortion).
  std::vector<Eigen::Vector3d> points = RandomPoints(calibration_, 40, 16);
  // Beyond the search box's top (z = 2.5 m): found by the search farther out only.
  points.push_back({0.4, 0.1, 2.8});
  points.push_back({-0.3, 0.2, 2.9});
  SyntheticFrame frame = ProjectPoints(calibration_, points, 0.05, 17);
  frame.AddBlob(3, Eigen::Vector2d(std::nan(""), 10.0), 1.0, -1);  // undistortion fails
  frame.Finish();
  const TriangulationRig rig(calibration_.cameras, test::VolumeParams(calibration_));
  std::vector<std::vector<UndistortedCentroid>> undistorted(frame.spans.size());
  std::vector<std::span<const UndistortedCentroid>> spans;
  int failed = 0;
  for (size_t c = 0; c < frame.spans.size(); ++c) {
    for (const Centroid& centroid : frame.spans[c]) {
      undistorted[c].emplace_back();
      failed += !rig.UndistortCentroid(static_cast<int>(c), centroid.x, centroid.y,
                                       &undistorted[c].back());
    }
    spans.emplace_back(undistorted[c]);
  }
  EXPECT_EQ(failed, 1);
  FramePoints made_here, beforehand;
  TriangulateFrame(rig, frame.spans, &workspace_, &made_here);
  TriangulateFrame(rig, frame.spans, spans, &workspace_, &beforehand);
  ASSERT_GE(made_here.points.size(), 40u);
  ASSERT_EQ(made_here.counts.outside_volume, 2);
  ExpectSameBits(made_here, beforehand);
}

TEST_F(FrameTriangulatorTest, VirtualMarkersReplayedUnderOtherLimitsGiveTheSameBits) {
  // mc-triangulate's noise pass records each frame's virtual markers under
  // the loose limit; the writing pass, with tight per-camera limits, replays
  // them and must come out as if it had searched alone: the same points, rays
  // and residuals, and the same points outside the volume.
  const TriangulationParams loose = test::VolumeParams(calibration_);
  TriangulationParams tight = loose;
  tight.camera_max_residual_px.assign(calibration_.cameras.size(), 0.25);
  tight.camera_max_residual_px[2] = 0.15;
  const TriangulationRig loose_rig(calibration_.cameras, loose);
  const TriangulationRig tight_rig(calibration_.cameras, tight);
  int differs_from_loose = 0;
  size_t recorded = 0;
  for (uint64_t seed = 0; seed < 6; ++seed) {
    std::vector<Eigen::Vector3d> points = RandomPoints(calibration_, 30 + 10 * seed, 30 + seed);
    points.push_back({0.4, 0.1, 2.8});  // beyond the search box: the search farther out
    points.push_back({-0.3, 0.2, 2.9});
    SyntheticFrame frame = ProjectPoints(calibration_, points, 0.1, 40 + seed);
    // Blobs displaced by 0.3-0.5 px, which the tight limits drop and the
    // loose one keeps, a duplicate blob and a stray one.
    for (int c = 0; c < 10; c += 3) {
      Centroid& blob = frame.blobs[c][seed % frame.blobs[c].size()];
      blob.x += 0.3f + 0.05f * c;
      frame.AddBlob(c, Eigen::Vector2d(blob.x + 0.6, blob.y), 1.0, -1);
    }
    frame.AddBlob(5, Eigen::Vector2d(300, 400), 2.0, -1);
    frame.Finish();
    FramePoints alone, loose_points, replayed;
    VirtualMarkerRecord record;
    TriangulateFrame(tight_rig, frame.spans, &workspace_, &alone);
    TriangulateFrame(loose_rig, frame.spans, {}, &workspace_, &loose_points, &record, nullptr);
    TriangulateFrame(tight_rig, frame.spans, {}, &workspace_, &replayed, nullptr, &record);
    SCOPED_TRACE("seed " + std::to_string(seed));
    ASSERT_GE(alone.points.size(), points.size() - 2);
    EXPECT_EQ(alone.counts.outside_volume, 2);
    ExpectSameBits(alone, replayed);
    recorded += record.entries.size();
    // The limits matter in these frames: replaying is not reusing the
    // loose pass's points.
    bool same = alone.rays.size() == loose_points.rays.size();
    for (size_t r = 0; same && r < alone.rays.size(); ++r) {
      same = alone.rays[r].centroid == loose_points.rays[r].centroid &&
             alone.rays[r].residual_px == loose_points.rays[r].residual_px;
    }
    differs_from_loose += !same;
  }
  EXPECT_GE(recorded, 6u * 30);
  EXPECT_GE(differs_from_loose, 3);
}

}  // namespace
}  // namespace mc
