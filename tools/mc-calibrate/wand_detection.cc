#include "tools/mc-calibrate/wand_detection.h"

#include <cmath>

#include "core/util/error.h"

namespace mc {

void WandDetectionOptions::Validate() const {
  if (!(max_line_distance_px >= 0)) throw UsageError("wand detection: max_line_distance_px >= 0");
  if (!(max_line_distance_fraction >= 0))
    throw UsageError("wand detection: max_line_distance_fraction must be >= 0");
  if (!(ratio_tolerance > 0 && ratio_tolerance < 1))
    throw UsageError("wand detection: ratio_tolerance must be in (0, 1)");
  if (!(min_length_px > 0)) throw UsageError("wand detection: min_length_px must be > 0");
  if (max_blobs < 3) throw UsageError("wand detection: max_blobs must be >= 3");
}

std::vector<std::array<int, 3>> FindWandCandidates(std::span<const Eigen::Vector2d> blobs,
                                                   const Wand& wand,
                                                   const WandDetectionOptions& options) {
  std::vector<std::array<int, 3>> found;
  const int n = static_cast<int>(blobs.size());
  const double log_ratio = std::log(wand.distance_ratio());
  const double tolerance = options.ratio_tolerance * std::abs(log_ratio);
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const Eigen::Vector2d axis = blobs[b] - blobs[a];
      const double length = axis.norm();
      if (length < options.min_length_px) continue;
      const Eigen::Vector2d unit = axis / length;
      const double max_distance =
          options.max_line_distance_px + options.max_line_distance_fraction * length;
      for (int m = 0; m < n; ++m) {
        if (m == a || m == b) continue;
        const Eigen::Vector2d from_a = blobs[m] - blobs[a];
        const double along = from_a.dot(unit);
        const double across = std::abs(from_a.x() * unit.y() - from_a.y() * unit.x());
        if (across > max_distance || along <= 0 || along >= length) continue;
        const double image_log_ratio = std::log(along / (length - along));
        if (std::abs(image_log_ratio - log_ratio) < tolerance) {
          found.push_back({a, m, b});
        } else if (std::abs(-image_log_ratio - log_ratio) < tolerance) {
          found.push_back({b, m, a});
        }
      }
    }
  }
  return found;
}

std::vector<WandSighting> DetectWand(const CentroidsData& centroids, const Wand& wand,
                                     const WandDetectionOptions& options,
                                     WandDetectionSummary* summary) {
  options.Validate();
  const int C = centroids.num_cameras();
  WandDetectionSummary local;
  local.sightings_per_camera.assign(C, 0);
  local.ambiguous_per_camera.assign(C, 0);
  local.crowded_per_camera.assign(C, 0);
  std::vector<WandSighting> sightings;
  std::vector<Eigen::Vector2d> blobs;
  for (int64_t f = 0; f < centroids.num_frames(); ++f) {
    int cameras_here = 0;
    for (int c = 0; c < C; ++c) {
      if (centroids.Status(f, c) != FrameStatus::kOk) continue;
      const std::span<const Centroid> range = centroids.Range(f, c);
      if (wand.marker_count == 2) {
        if (range.size() < 2) continue;
        if (range.size() > 2) {
          ++local.crowded_per_camera[c];
          continue;
        }
        WandSighting sighting;
        sighting.frame = f;
        sighting.camera = c;
        sighting.pixel[0] = Eigen::Vector2d(range[0].x, range[0].y);
        sighting.pixel[1] = Eigen::Vector2d(range[1].x, range[1].y);
        sighting.pixel[2] = sighting.pixel[1];
        if ((sighting.pixel[1] - sighting.pixel[0]).norm() < options.min_length_px) continue;
        sightings.push_back(sighting);
        ++local.sightings_per_camera[c];
        ++cameras_here;
        continue;
      }
      if (range.size() < 3) continue;
      if (static_cast<int>(range.size()) > options.max_blobs) {
        ++local.crowded_per_camera[c];
        continue;
      }
      blobs.clear();
      for (const Centroid& centroid : range) blobs.emplace_back(centroid.x, centroid.y);
      const std::vector<std::array<int, 3>> candidates = FindWandCandidates(blobs, wand, options);
      if (candidates.empty()) continue;
      if (candidates.size() > 1) {
        ++local.ambiguous_per_camera[c];
        continue;
      }
      WandSighting sighting;
      sighting.frame = f;
      sighting.camera = c;
      for (int k = 0; k < 3; ++k) sighting.pixel[k] = blobs[candidates[0][k]];
      sightings.push_back(sighting);
      ++local.sightings_per_camera[c];
      ++cameras_here;
    }
    if (cameras_here >= 2) ++local.frames_with_two_cameras;
  }
  if (summary) *summary = std::move(local);
  return sightings;
}

}  // namespace mc
