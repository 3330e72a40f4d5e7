#pragma once

// Ground truth of a synthetic trial (mc-synth), in the group /truth of the
// same file. No processing stage ever reads it (their readers never open
// /truth); only mc-eval does, through ReadTruth. CopyWithoutTruth makes the
// copies on which tests run the stages to prove it.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "formats/stage/trial_info.h"

namespace mc {

namespace h5 {
class File;
}  // namespace h5

// Every member is optional: an empty vector is absent from the file.
struct TruthData {
  std::vector<std::string> marker_names;      // M
  int num_frames = 0;                         // T (the file's frames)
  std::vector<double> marker_position;        // T*M*3, m, world frame; NaN when not simulated
  std::vector<std::string> coordinate_names;  // DOF
  std::vector<double> q;                      // T*DOF

  // Every marker's projection per camera-frame, CSR like the centroids
  // (row = frame * C + camera, C = camera_ids.size()).
  std::vector<std::string> camera_ids;            // C
  std::vector<int64_t> projection_offsets;        // T*C + 1
  std::vector<int32_t> projection_marker;         // marker index
  std::vector<float> projection_x, projection_y;  // px, distorted image coordinates
  std::vector<uint8_t> projection_visible;        // 0 occluded or out of view, 1 visible

  // Parallel to the file's centroids (one per centroid): the marker index, or
  // kTruthGhost (ghost or noise) or kTruthMerged (several markers' blobs).
  std::vector<int32_t> centroid_marker;
  // Parallel to the file's points: the marker index, or kTruthGhost.
  std::vector<int32_t> point_marker;

  int num_markers() const { return static_cast<int>(marker_names.size()); }
  int num_coordinates() const { return static_cast<int>(coordinate_names.size()); }
  int num_cameras() const { return static_cast<int>(camera_ids.size()); }
  // The projections of camera `camera` in frame `frame`.
  IndexRange Projections(int64_t frame, int camera) const {
    int64_t row = frame * num_cameras() + camera;
    return {projection_offsets[row], projection_offsets[row + 1]};
  }
};

inline constexpr int32_t kTruthGhost = -1;
inline constexpr int32_t kTruthMerged = -2;

// The truth of a stage file of any kind, or nullopt when it has none.
// Validated (sizes, offsets, marker indices, and centroid_marker /
// point_marker against the file's centroids and points): a damaged truth is an
// InputError naming the dataset.
std::optional<TruthData> ReadTruth(const std::string& path);
std::optional<TruthData> ReadTruth(const h5::File& file);

// A copy of the stage file `in` at `out` (atomically) with everything but
// the group /truth.
void CopyWithoutTruth(const std::string& in, const std::string& out);

namespace stage_internal {
// What the file holds besides the truth, to check the truth against.
struct TruthContext {
  int64_t num_frames = 0;
  std::optional<size_t> num_centroids;  // nullopt: the file has no centroids
  std::optional<size_t> num_points;     // nullopt: the file has no points
};
// Writes /truth (the writers of every kind call it when given a truth).
void WriteTruth(h5::File& file, const TruthData& truth, const TruthContext& context);
}  // namespace stage_internal

}  // namespace mc
