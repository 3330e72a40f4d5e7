#pragma once

// Small in-memory trials for the mc-eval tests: a truth whose numbers are
// chosen so that every metric can be checked exactly, and stage data made from
// it (perfect outputs, which a test then spoils on purpose).

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/truth.h"
#include "tests/support/expect_error.h"
#include "tools/mc-eval/eval_common.h"

namespace mc::eval_test {

using test::ExpectInputError;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Whether marker m is visible in camera c in frame f.
using VisibleFn = std::function<bool(int f, int c, int m)>;

// Marker m in frame f sits at (0.1 m, 0.002 f, 1.0) metres: markers 100 mm
// apart. Its projection in camera c is (100 + 50 m + 0.5 f, 300 + 20 c) px,
// exact in float: projections 50 px apart.
inline Eigen::Vector3d TruePosition(int f, int m) { return {0.1 * m, 0.002 * f, 1.0}; }
inline Eigen::Vector2d TrueProjection(int f, int c, int m) {
  return {100.0 + 50.0 * m + 0.5 * f, 300.0 + 20.0 * c};
}

inline TruthData MakeTruth(
    int frames, int markers, int cameras,
    const VisibleFn& visible = [](int, int, int) { return true; }) {
  TruthData truth;
  truth.num_frames = frames;
  for (int m = 0; m < markers; ++m) truth.marker_names.push_back("M" + std::to_string(m));
  for (int c = 0; c < cameras; ++c) truth.camera_ids.push_back("cam" + std::to_string(c));
  truth.projection_offsets.push_back(0);
  for (int f = 0; f < frames; ++f) {
    for (int m = 0; m < markers; ++m) {
      const Eigen::Vector3d p = TruePosition(f, m);
      truth.marker_position.insert(truth.marker_position.end(), {p.x(), p.y(), p.z()});
    }
    for (int c = 0; c < cameras; ++c) {
      for (int m = 0; m < markers; ++m) {
        const Eigen::Vector2d x = TrueProjection(f, c, m);
        truth.projection_marker.push_back(m);
        truth.projection_x.push_back(static_cast<float>(x.x()));
        truth.projection_y.push_back(static_cast<float>(x.y()));
        truth.projection_visible.push_back(visible(f, c, m) ? 1 : 0);
      }
      truth.projection_offsets.push_back(static_cast<int64_t>(truth.projection_marker.size()));
    }
  }
  return truth;
}

inline TrialInfo MakeTrial(int frames, int first_frame = 0) {
  TrialInfo trial;
  trial.frame_rate_hz = 30.0;
  for (int f = 0; f < frames; ++f) trial.frame_index.push_back(first_frame + f);
  return trial;
}

inline Provenance MakeProvenance(const std::string& creator, std::vector<std::string> inputs = {}) {
  Provenance provenance;
  provenance.creator = creator;
  provenance.creator_version = "0.1.0";
  provenance.command_line = creator + " (test)";
  provenance.inputs = std::move(inputs);
  return provenance;
}

// A centroid exactly on every visible projection (in marker order); every
// camera-frame ok.
inline CentroidsData PerfectCentroids(const TruthData& truth) {
  CentroidsData data;
  data.trial = MakeTrial(truth.num_frames);
  data.camera_ids = truth.camera_ids;
  data.image_sizes.assign(truth.camera_ids.size(), {1024, 1024});
  data.offsets.push_back(0);
  for (int f = 0; f < truth.num_frames; ++f) {
    for (int c = 0; c < truth.num_cameras(); ++c) {
      const IndexRange range = truth.Projections(f, c);
      for (int64_t i = range.begin; i < range.end; ++i) {
        if (!truth.projection_visible[i]) continue;
        Centroid centroid;
        centroid.x = truth.projection_x[i];
        centroid.y = truth.projection_y[i];
        centroid.area = 12;
        centroid.radius = 2;
        centroid.roundness = 1;
        data.centroids.push_back(centroid);
      }
      data.offsets.push_back(static_cast<int64_t>(data.centroids.size()));
      data.status.push_back(static_cast<uint8_t>(FrameStatus::kOk));
    }
  }
  return data;
}

// Rebuilds the CSR offsets of `data` after per-camera-frame edits.
inline void SetCentroids(CentroidsData* data, const std::vector<std::vector<Centroid>>& rows) {
  data->centroids.clear();
  data->offsets.assign(1, 0);
  for (const auto& row : rows) {
    data->centroids.insert(data->centroids.end(), row.begin(), row.end());
    data->offsets.push_back(static_cast<int64_t>(data->centroids.size()));
  }
}
inline std::vector<std::vector<Centroid>> CentroidRows(const CentroidsData& data) {
  std::vector<std::vector<Centroid>> rows;
  for (size_t r = 0; r + 1 < data.offsets.size(); ++r) {
    rows.emplace_back(data.centroids.begin() + data.offsets[r],
                      data.centroids.begin() + data.offsets[r + 1]);
  }
  return rows;
}

// A point exactly on every reconstructable marker (at the truth's position),
// in marker order.
inline PointsData PerfectPoints(const TruthData& truth) {
  const std::vector<uint8_t> reconstructable = ReconstructableMarkers(truth);
  PointsData data;
  data.trial = MakeTrial(truth.num_frames);
  data.camera_ids = truth.camera_ids;
  data.offsets.push_back(0);
  data.ray_offsets.push_back(0);
  const int markers = truth.num_markers();
  for (int f = 0; f < truth.num_frames; ++f) {
    for (int m = 0; m < markers; ++m) {
      if (!reconstructable[static_cast<size_t>(f) * markers + m]) continue;
      data.position.push_back(
          Eigen::Vector3d(&truth.marker_position[3 * (static_cast<size_t>(f) * markers + m)]));
      data.residual_px.push_back(0.0f);
      data.ray_distance_m.push_back(0.0f);
      data.ray_offsets.push_back(data.ray_offsets.back());
    }
    data.offsets.push_back(static_cast<int64_t>(data.position.size()));
  }
  return data;
}

// Appends a point to frame `frame` of `data` (the frames after it shift).
inline void AddPoint(PointsData* data, int frame, const Eigen::Vector3d& position) {
  const int64_t at = data->offsets[frame + 1];
  data->position.insert(data->position.begin() + at, position);
  data->residual_px.insert(data->residual_px.begin() + at, 0.0f);
  data->ray_distance_m.insert(data->ray_distance_m.begin() + at, 0.0f);
  data->ray_offsets.push_back(data->ray_offsets.back());
  for (size_t f = frame + 1; f < data->offsets.size(); ++f) ++data->offsets[f];
}

// Every reconstructable marker labeled at the truth's position; others NaN.
inline LabelsData PerfectLabels(const TruthData& truth) {
  const std::vector<uint8_t> reconstructable = ReconstructableMarkers(truth);
  LabelsData data;
  data.trial = MakeTrial(truth.num_frames);
  data.marker_names = truth.marker_names;
  data.num_frames = truth.num_frames;
  const int markers = truth.num_markers();
  const size_t slots = static_cast<size_t>(truth.num_frames) * markers;
  data.position.assign(3 * slots, kNaN);
  data.confidence.assign(slots, 0.0f);
  data.flags.assign(slots, 0);
  data.point_index.assign(slots, -1);
  data.unlabeled_offsets.assign(truth.num_frames + 1, 0);
  for (int f = 0; f < truth.num_frames; ++f) {
    for (int m = 0; m < markers; ++m) {
      const size_t slot = static_cast<size_t>(f) * markers + m;
      if (!reconstructable[slot]) continue;
      for (int k = 0; k < 3; ++k) data.position[3 * slot + k] = truth.marker_position[3 * slot + k];
      data.confidence[slot] = 1.0f;
      data.flags[slot] = kLabelMeasured;
    }
  }
  return data;
}

inline void SetLabel(LabelsData* data, int frame, int marker, const Eigen::Vector3d& p) {
  const size_t slot = static_cast<size_t>(frame) * data->num_markers() + marker;
  for (int k = 0; k < 3; ++k) data->position[3 * slot + k] = p[k];
}

}  // namespace mc::eval_test
