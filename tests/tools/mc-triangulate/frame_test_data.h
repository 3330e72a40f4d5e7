#pragma once

// Synthetic frames for the per-frame tests: markers projected through the
// studio10 rig (models/studio10.yaml), with the truth of which blob is which.

#include <Eigen/Core>
#include <algorithm>
#include <random>
#include <span>
#include <vector>

#include "formats/calibration/calibration_file.h"
#include "formats/stage/centroids_file.h"
#include "tests/support/test_support.h"
#include "tools/mc-triangulate/frame_triangulator.h"

namespace mc::test {

inline Calibration Studio10() {
  return ReadCalibrationFile((SourceDir() / "models" / "studio10.yaml").string());
}

inline TriangulationParams VolumeParams(const Calibration& calibration) {
  TriangulationParams params;
  params.has_volume = true;
  params.volume_min = calibration.volume_min;
  params.volume_max = calibration.volume_max;
  return params;
}

// One frame: per camera its blobs, and per blob the marker it images (-1 for
// a blob added by hand).
struct SyntheticFrame {
  std::vector<std::vector<Centroid>> blobs;
  std::vector<std::vector<int>> marker;
  std::vector<std::span<const Centroid>> spans;

  void Finish() {
    spans.clear();
    for (const auto& list : blobs) spans.emplace_back(list);
  }
  void AddBlob(int camera, const Eigen::Vector2d& pixel, double radius_px, int marker_index) {
    Centroid blob;
    blob.x = static_cast<float>(pixel.x());
    blob.y = static_cast<float>(pixel.y());
    blob.radius = static_cast<float>(radius_px);
    blob.area = static_cast<float>(M_PI * radius_px * radius_px);
    blob.roundness = 1;
    blobs[camera].push_back(blob);
    marker[camera].push_back(marker_index);
  }
};

// Projects `points` into every camera where `visible(marker, camera)`, with
// Gaussian noise of `noise_px` per axis (seeded), blob radius from a 14 mm
// marker, then sorts each camera's blobs in raster order.
template <typename Visible>
SyntheticFrame ProjectPoints(const Calibration& calibration,
                             const std::vector<Eigen::Vector3d>& points, double noise_px,
                             uint64_t seed, const Visible& visible) {
  SyntheticFrame frame;
  const int C = static_cast<int>(calibration.cameras.size());
  frame.blobs.resize(C);
  frame.marker.resize(C);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, noise_px > 0 ? noise_px : 1);
  for (int c = 0; c < C; ++c) {
    const Camera& camera = calibration.cameras[c];
    for (int m = 0; m < static_cast<int>(points.size()); ++m) {
      Eigen::Vector2d pixel;
      if (!visible(m, c) || !ProjectToPixel(camera, points[m], &pixel)) continue;
      if (noise_px > 0) pixel += Eigen::Vector2d(noise(rng), noise(rng));
      if (!camera.InImage(pixel)) continue;
      const double depth = (camera.camera_from_world() * points[m]).z();
      frame.AddBlob(c, pixel, camera.intrinsics.fx * 0.007 / depth, m);
    }
    // Raster order, as detectors report blobs.
    std::vector<int> order(frame.blobs[c].size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const Centroid& x = frame.blobs[c][a];
      const Centroid& y = frame.blobs[c][b];
      return std::make_pair(x.y, x.x) < std::make_pair(y.y, y.x);
    });
    std::vector<Centroid> blobs;
    std::vector<int> markers;
    for (int i : order) {
      blobs.push_back(frame.blobs[c][i]);
      markers.push_back(frame.marker[c][i]);
    }
    frame.blobs[c] = blobs;
    frame.marker[c] = markers;
  }
  frame.Finish();
  return frame;
}

inline SyntheticFrame ProjectPoints(const Calibration& calibration,
                                    const std::vector<Eigen::Vector3d>& points, double noise_px,
                                    uint64_t seed) {
  return ProjectPoints(calibration, points, noise_px, seed, [](int, int) { return true; });
}

// `count` points uniformly in the calibration's volume, `margin` from its faces.
inline std::vector<Eigen::Vector3d> RandomPoints(const Calibration& calibration, int count,
                                                 uint64_t seed, double margin = 0.1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::vector<Eigen::Vector3d> points(count);
  for (Eigen::Vector3d& x : points) {
    for (int k = 0; k < 3; ++k) {
      const double lo = calibration.volume_min[k] + margin;
      const double hi = calibration.volume_max[k] - margin;
      x[k] = lo + uniform(rng) * (hi - lo);
    }
  }
  return points;
}

// The marker every ray of `point` images, or -2 when they disagree (-1 for
// hand-made blobs).
inline int MarkerOf(const FramePoints& out, const TriangulatedPoint& point,
                    const SyntheticFrame& frame) {
  int marker = -3;
  for (int r = point.ray_begin; r < point.ray_begin + point.ray_count; ++r) {
    const int m = frame.marker[out.rays[r].camera][out.rays[r].centroid];
    if (marker == -3) marker = m;
    if (m != marker) return -2;
  }
  return marker;
}

}  // namespace mc::test
