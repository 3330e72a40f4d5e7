#pragma once

// Virtual-studio trials for the mc-triangulate tests: mc-synth writes the
// centroids (with /truth); an oracle triangulates the truly corresponding
// centroids with the same refinement as mc-triangulate; mc-eval's ScorePoints
// scores both; Composition says which blobs each reconstructed point took.

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "formats/calibration/calibration_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/truth.h"
#include "tests/support/test_support.h"
#include "tools/mc-eval/score_points.h"
#include "tools/mc-triangulate/frame_triangulator.h"
#include "tools/mc-triangulate/triangulate.h"

namespace mc::test {

struct SynthTrial {
  TempDir dir;
  std::string c2d = dir.File("t.c2d.h5");
  std::string studio_points = dir.File("studio.m3d.h5");  // mc-synth's own oracle points
  CentroidsData centroids;
  TruthData truth;
  Calibration calibration;
};

// Runs mc-synth with `flags` (plus -q and the outputs) and reads the result.
inline void MakeSynthTrial(const std::string& flags, SynthTrial* trial) {
  const CommandResult r = RunCommand(ToolPath("mc-synth") + " -q " + flags + " --centroids-out " +
                                     trial->c2d + " --points-out " + trial->studio_points);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  trial->centroids = ReadCentroidsFile(trial->c2d);
  std::optional<TruthData> truth = ReadTruth(trial->c2d);
  ASSERT_TRUE(truth.has_value());
  trial->truth = std::move(*truth);
  trial->calibration = ParseCalibrationYaml(trial->centroids.trial.calibration_yaml, trial->c2d);
}

// The oracle: per frame and marker, the centroids the truth assigns to that
// marker alone (merged blobs and ghosts excluded), when at least
// `min_cameras`, triangulated linearly and refined on the reprojection error
// exactly as mc-triangulate refines its points.
inline PointsData OraclePoints(const SynthTrial& trial, int min_cameras) {
  TriangulationParams params;
  params.min_cameras = min_cameras;
  params.has_volume = false;  // the oracle keeps every marker it can triangulate
  const TriangulationRig rig(trial.calibration.cameras, params);
  PointsData points;
  points.trial = trial.centroids.trial;
  points.camera_ids = trial.centroids.camera_ids;
  points.offsets.push_back(0);
  points.ray_offsets.push_back(0);
  const int markers = trial.truth.num_markers();
  for (int64_t f = 0; f < trial.centroids.num_frames(); ++f) {
    for (int m = 0; m < markers; ++m) {
      std::vector<RayObservation> rays;
      std::vector<Ray> lines;
      for (int c = 0; c < trial.centroids.num_cameras(); ++c) {
        const IndexRange range = trial.centroids.Indices(f, c);
        for (int64_t i = range.begin; i < range.end; ++i) {
          if (trial.truth.centroid_marker[i] != m) continue;
          RayObservation ray;
          const Centroid& centroid = trial.centroids.centroids[i];
          if (!rig.MakeRay(c, centroid.x, centroid.y, centroid.radius,
                           static_cast<int>(i - range.begin), &ray)) {
            continue;
          }
          rays.push_back(ray);
          Ray line;
          line.origin = rig.camera(c).center;
          line.direction = ray.direction;
          lines.push_back(line);
        }
      }
      if (static_cast<int>(rays.size()) < min_cameras) continue;
      Eigen::Vector3d x;
      if (!IntersectRays(lines.data(), static_cast<int>(lines.size()), &x)) continue;
      std::vector<const RayObservation*> pointers;
      for (const RayObservation& ray : rays) pointers.push_back(&ray);
      std::vector<double> px(rays.size()), dm(rays.size());
      if (!RefinePoint(rig, pointers.data(), static_cast<int>(rays.size()), &x, px.data(),
                       dm.data())) {
        continue;
      }
      points.position.push_back(x);
      points.residual_px.push_back(0);
      points.ray_distance_m.push_back(0);
      for (const RayObservation& ray : rays) {
        points.ray_camera.push_back(ray.camera);
        points.ray_centroid.push_back(ray.centroid);
      }
      points.ray_offsets.push_back(static_cast<int64_t>(points.ray_camera.size()));
    }
    points.offsets.push_back(static_cast<int64_t>(points.position.size()));
  }
  return points;
}

// Which blobs the points took, by the truth of the centroids.
struct Composition {
  int64_t points = 0;
  int64_t with_merged_blob = 0;  // took a blob of several markers
  int64_t with_ghost_blob = 0;   // took a ghost blob
  int64_t mixed_markers = 0;     // took blobs of two or more markers
  int64_t centroids_reused = 0;  // a centroid in more than one point (must be 0)
};

inline Composition CompositionOf(const PointsData& points, const SynthTrial& trial) {
  Composition out;
  out.points = points.num_points();
  std::vector<int> uses(trial.centroids.centroids.size(), 0);
  const int C = trial.centroids.num_cameras();
  for (int64_t f = 0; f < points.num_frames(); ++f) {
    const IndexRange range = points.Points(f);
    for (int64_t p = range.begin; p < range.end; ++p) {
      int marker = -100;
      bool merged = false, ghost = false, mixed = false;
      const IndexRange rays = points.Rays(p);
      for (int64_t r = rays.begin; r < rays.end; ++r) {
        const int64_t global =
            trial.centroids.offsets[f * C + points.ray_camera[r]] + points.ray_centroid[r];
        ++uses[global];
        const int m = trial.truth.centroid_marker[global];
        merged |= m == kTruthMerged;
        ghost |= m == kTruthGhost;
        if (m >= 0) {
          if (marker != -100 && marker != m) mixed = true;
          marker = m;
        }
      }
      out.with_merged_blob += merged;
      out.with_ghost_blob += ghost;
      out.mixed_markers += mixed;
    }
  }
  for (int u : uses) out.centroids_reused += u > 1;
  return out;
}

}  // namespace mc::test
