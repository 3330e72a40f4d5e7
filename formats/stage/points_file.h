#pragma once

// mc.points (*.m3d.h5), written by mc-triangulate: the unlabeled 3D points of
// every frame and the rays (centroids) that made each (formats/SPEC.md,
// "Points file").

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "formats/stage/provenance.h"
#include "formats/stage/trial_info.h"
#include "formats/stage/truth.h"

namespace mc {

namespace h5 {
class File;
}  // namespace h5

struct PointsData {
  TrialInfo trial;
  std::vector<int64_t> offsets;           // T + 1 offsets into the per-point arrays
  std::vector<Eigen::Vector3d> position;  // N, m, world frame
  std::vector<float> residual_px;         // N, RMS reprojection error of its rays
  std::vector<float> ray_distance_m;      // N, RMS distance of its rays to the point
  std::vector<int64_t> ray_offsets;       // N + 1 offsets into the ray arrays
  std::vector<int32_t> ray_camera;        // R, index into camera_ids
  std::vector<int32_t> ray_centroid;      // R, index within that camera-frame's centroids
  std::vector<std::string> camera_ids;    // C, the centroids file's cameras
  // T: points mc-triangulate dropped in each frame because they lay outside
  // the capture volume; empty when not counted (no volume, older files).
  std::vector<int32_t> outside_volume;

  int64_t num_frames() const { return static_cast<int64_t>(trial.frame_index.size()); }
  int64_t num_points() const { return static_cast<int64_t>(position.size()); }
  int num_cameras() const { return static_cast<int>(camera_ids.size()); }
  // The points of frame `frame`.
  IndexRange Points(int64_t frame) const { return {offsets[frame], offsets[frame + 1]}; }
  // The rays of point `point` (a global index).
  IndexRange Rays(int64_t point) const { return {ray_offsets[point], ray_offsets[point + 1]}; }
};

// Writes the file atomically (truth optional, to /truth); inconsistent data
// are a bug of the caller (MC_CHECK).
void WritePointsFile(const std::string& path, const PointsData& data, const Provenance& provenance,
                     const TruthData* truth = nullptr);
// Reads and validates; throws InputError naming the file and the dataset.
PointsData ReadPointsFile(const std::string& path);

void WritePoints(h5::File& file, const PointsData& data, const Provenance& provenance,
                 const TruthData* truth = nullptr);
PointsData ReadPoints(const h5::File& file);

}  // namespace mc
