#pragma once

// Small but complete stage file contents for the tests, and comparisons that
// treat NaN as equal to NaN (bit for bit).

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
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

namespace mc::test {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

template <typename T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

inline Provenance SampleProvenance(const std::string& creator) {
  Provenance provenance;
  provenance.creator = creator;
  provenance.creator_version = "0.1.0";
  provenance.command_line = creator + " in.h5 -o 'out file.h5'";
  provenance.inputs = {"in.h5", "calibration.yaml"};
  provenance.history = {"mc-record 0.1.0 at 2024-01-01T00:00:00Z: mc-record -o in.frames.h5"};
  return provenance;
}

inline TrialInfo SampleTrial(int frames) {
  TrialInfo trial;
  trial.frame_rate_hz = 120.0;
  for (int t = 0; t < frames; ++t) trial.frame_index.push_back(1000 + 2 * t);
  trial.calibration_yaml = "format: mc.calibration\nformat_version: 1\ncameras: []\n";
  trial.model_yaml = "format: mc.model\nformat_version: 1\nname: tiny\n";
  return trial;
}

inline CentroidsData SampleCentroids(int frames = 5, int cameras = 3) {
  std::mt19937 random(11);
  CentroidsData data;
  data.trial = SampleTrial(frames);
  for (int c = 0; c < cameras; ++c) {
    data.camera_ids.push_back("cam0" + std::to_string(c + 1));
    data.image_sizes.push_back({1024 + 16 * c, 768});
  }
  data.offsets.push_back(0);
  for (int t = 0; t < frames; ++t) {
    for (int c = 0; c < cameras; ++c) {
      int count = (t + c) % 4;
      FrameStatus status = FrameStatus::kOk;
      if (t == 1 && c == 2) {
        count = 0;
        status = FrameStatus::kMissing;
      }
      if (t == 3 && c == 0) status = FrameStatus::kIncomplete;
      for (int i = 0; i < count; ++i) {
        Centroid centroid;
        centroid.x = 0.25f * static_cast<float>(random() % 4000);
        centroid.y = 0.125f * static_cast<float>(random() % 6000);
        centroid.area = static_cast<float>(5 + random() % 50);
        centroid.peak = static_cast<float>(random() % 256);
        centroid.sum_intensity = centroid.area * centroid.peak * 0.6f;
        centroid.radius = std::sqrt(centroid.area / 3.14159f);
        centroid.roundness = 0.5f + 0.001f * static_cast<float>(random() % 500);
        centroid.flags = static_cast<uint32_t>(random() % 8);
        data.centroids.push_back(centroid);
      }
      data.offsets.push_back(static_cast<int64_t>(data.centroids.size()));
      data.status.push_back(static_cast<uint8_t>(status));
    }
  }
  return data;
}

inline void ExpectEqual(const CentroidsData& a, const CentroidsData& b) {
  EXPECT_EQ(a.trial.frame_rate_hz, b.trial.frame_rate_hz);
  EXPECT_EQ(a.trial.frame_index, b.trial.frame_index);
  EXPECT_EQ(a.trial.calibration_yaml, b.trial.calibration_yaml);
  EXPECT_EQ(a.trial.model_yaml, b.trial.model_yaml);
  EXPECT_EQ(a.camera_ids, b.camera_ids);
  EXPECT_EQ(a.image_sizes, b.image_sizes);
  EXPECT_EQ(a.offsets, b.offsets);
  EXPECT_EQ(a.status, b.status);
  ASSERT_EQ(a.centroids.size(), b.centroids.size());
  if (!a.centroids.empty()) {
    EXPECT_EQ(
        std::memcmp(a.centroids.data(), b.centroids.data(), a.centroids.size() * sizeof(Centroid)),
        0);
  }
}

inline PointsData SamplePoints(int frames = 4) {
  PointsData data;
  data.trial = SampleTrial(frames);
  data.camera_ids = {"cam01", "cam02", "cam03"};
  data.offsets.push_back(0);
  data.ray_offsets.push_back(0);
  for (int t = 0; t < frames; ++t) {
    for (int p = 0; p < t + 1; ++p) {
      data.position.emplace_back(0.1 * t, -0.2 * p, 1.0 + 1e-9 * p);
      data.residual_px.push_back(0.3f + 0.01f * p);
      data.ray_distance_m.push_back(t == 2 && p == 1 ? kNaNf : 0.001f * p);
      int rays = 2 + (p % 2);
      for (int r = 0; r < rays; ++r) {
        data.ray_camera.push_back(r);
        data.ray_centroid.push_back(p + r);
      }
      data.ray_offsets.push_back(static_cast<int64_t>(data.ray_camera.size()));
    }
    data.offsets.push_back(static_cast<int64_t>(data.position.size()));
  }
  return data;
}

inline void ExpectEqual(const PointsData& a, const PointsData& b) {
  EXPECT_EQ(a.trial.frame_index, b.trial.frame_index);
  EXPECT_EQ(a.trial.calibration_yaml, b.trial.calibration_yaml);
  EXPECT_EQ(a.offsets, b.offsets);
  ASSERT_EQ(a.position.size(), b.position.size());
  for (size_t i = 0; i < a.position.size(); ++i) EXPECT_EQ(a.position[i], b.position[i]) << i;
  EXPECT_TRUE(SameBits(a.residual_px, b.residual_px));
  EXPECT_TRUE(SameBits(a.ray_distance_m, b.ray_distance_m));
  EXPECT_EQ(a.ray_offsets, b.ray_offsets);
  EXPECT_EQ(a.ray_camera, b.ray_camera);
  EXPECT_EQ(a.ray_centroid, b.ray_centroid);
  EXPECT_EQ(a.camera_ids, b.camera_ids);
}

inline LabelsData SampleLabels(int frames = 6, int markers = 4, int dof = 7) {
  LabelsData data;
  data.trial = SampleTrial(frames);
  data.num_frames = frames;
  for (int m = 0; m < markers; ++m) data.marker_names.push_back("M" + std::to_string(m));
  data.unlabeled_offsets.push_back(0);
  for (int t = 0; t < frames; ++t) {
    for (int m = 0; m < markers; ++m) {
      bool unseen = (t + m) % 5 == 0;
      for (int k = 0; k < 3; ++k) data.position.push_back(unseen ? kNaN : 0.01 * t + m + 0.1 * k);
      data.confidence.push_back(unseen ? kNaNf : 0.9f);
      data.flags.push_back(unseen ? 0
                                  : (m == 1 ? kLabelPredicted : kLabelMeasured | kLabelRelabeled));
      data.point_index.push_back(unseen ? -1 : m);
    }
    for (int u = 0; u < t % 3; ++u) data.unlabeled_position.emplace_back(t, u, -1.5);
    data.unlabeled_offsets.push_back(static_cast<int64_t>(data.unlabeled_position.size()));
    for (int d = 0; d < dof; ++d) data.tracking_pose.push_back(0.001 * t * d);
  }
  data.tracking_dof = dof;
  return data;
}

inline void ExpectEqual(const LabelsData& a, const LabelsData& b) {
  EXPECT_EQ(a.trial.frame_index, b.trial.frame_index);
  EXPECT_EQ(a.trial.model_yaml, b.trial.model_yaml);
  EXPECT_EQ(a.marker_names, b.marker_names);
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_TRUE(SameBits(a.position, b.position));
  EXPECT_TRUE(SameBits(a.confidence, b.confidence));
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_EQ(a.point_index, b.point_index);
  EXPECT_EQ(a.unlabeled_offsets, b.unlabeled_offsets);
  ASSERT_EQ(a.unlabeled_position.size(), b.unlabeled_position.size());
  for (size_t i = 0; i < a.unlabeled_position.size(); ++i) {
    EXPECT_EQ(a.unlabeled_position[i], b.unlabeled_position[i]);
  }
  EXPECT_TRUE(SameBits(a.tracking_pose, b.tracking_pose));
  EXPECT_EQ(a.tracking_dof, b.tracking_dof);
}

inline PoseData SamplePose(int frames = 5, int dof = 9, int markers = 3) {
  PoseData data;
  data.trial = SampleTrial(frames);
  data.num_frames = frames;
  for (int d = 0; d < dof; ++d) data.coordinate_names.push_back("link" + std::to_string(d) + ".rx");
  for (int m = 0; m < markers; ++m) data.marker_names.push_back("M" + std::to_string(m));
  for (int t = 0; t < frames; ++t) {
    for (int d = 0; d < dof; ++d) data.q.push_back(t == 4 ? kNaN : 0.01 * t - 0.02 * d);
    data.residual_rms_m.push_back(0.002f * t);
    data.residual_max_m.push_back(0.004f * t);
    for (int m = 0; m < markers; ++m) data.marker_residual_m.push_back(m == t % 3 ? kNaNf : 0.001f);
    data.status.push_back(t == 4 ? kPoseFailed : kPoseConverged | (t == 2 ? kPoseHitLimit : 0));
  }
  return data;
}

inline void ExpectEqual(const PoseData& a, const PoseData& b) {
  EXPECT_EQ(a.trial.frame_index, b.trial.frame_index);
  EXPECT_EQ(a.trial.frame_rate_hz, b.trial.frame_rate_hz);
  EXPECT_EQ(a.coordinate_names, b.coordinate_names);
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_TRUE(SameBits(a.q, b.q));
  EXPECT_TRUE(SameBits(a.residual_rms_m, b.residual_rms_m));
  EXPECT_TRUE(SameBits(a.residual_max_m, b.residual_max_m));
  EXPECT_TRUE(SameBits(a.marker_residual_m, b.marker_residual_m));
  EXPECT_EQ(a.marker_names, b.marker_names);
  EXPECT_EQ(a.status, b.status);
}

// A truth for a file of `frames` frames with `centroids` centroids and
// `points` points (0: none).
inline TruthData SampleTruth(int frames, size_t centroids, size_t points, int cameras = 2) {
  TruthData truth;
  truth.num_frames = frames;
  truth.marker_names = {"LASI", "RASI", "C7"};
  truth.coordinate_names = {"pelvis.tx", "pelvis.ty"};
  truth.camera_ids.clear();
  for (int c = 0; c < cameras; ++c) truth.camera_ids.push_back("cam0" + std::to_string(c + 1));
  truth.projection_offsets.push_back(0);
  for (int t = 0; t < frames; ++t) {
    for (int m = 0; m < 3; ++m) {
      for (int k = 0; k < 3; ++k) truth.marker_position.push_back(t + 0.1 * m + 0.01 * k);
    }
    truth.q.push_back(0.5 * t);
    truth.q.push_back(t == 1 ? kNaN : -0.5 * t);
    for (int c = 0; c < cameras; ++c) {
      for (int m = 0; m < 3; ++m) {
        truth.projection_marker.push_back(m);
        truth.projection_x.push_back(100.5f * m + c);
        truth.projection_y.push_back(50.25f * t);
        truth.projection_visible.push_back((t + m + c) % 4 != 0);
      }
      truth.projection_offsets.push_back(static_cast<int64_t>(truth.projection_marker.size()));
    }
  }
  for (size_t i = 0; i < centroids; ++i) {
    truth.centroid_marker.push_back(static_cast<int32_t>(i % 5) - 2);
  }
  for (size_t i = 0; i < points; ++i) truth.point_marker.push_back(static_cast<int32_t>(i % 4) - 1);
  return truth;
}

inline void ExpectEqual(const TruthData& a, const TruthData& b) {
  EXPECT_EQ(a.marker_names, b.marker_names);
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_TRUE(SameBits(a.marker_position, b.marker_position));
  EXPECT_EQ(a.coordinate_names, b.coordinate_names);
  EXPECT_TRUE(SameBits(a.q, b.q));
  EXPECT_EQ(a.camera_ids, b.camera_ids);
  EXPECT_EQ(a.projection_offsets, b.projection_offsets);
  EXPECT_EQ(a.projection_marker, b.projection_marker);
  EXPECT_TRUE(SameBits(a.projection_x, b.projection_x));
  EXPECT_TRUE(SameBits(a.projection_y, b.projection_y));
  EXPECT_EQ(a.projection_visible, b.projection_visible);
  EXPECT_EQ(a.centroid_marker, b.centroid_marker);
  EXPECT_EQ(a.point_marker, b.point_marker);
}

}  // namespace mc::test
