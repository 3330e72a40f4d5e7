#include "tools/mc-report/trial_figures.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <string_view>

#include "core/geometry/camera.h"
#include "core/kinematics/kinematics.h"
#include "core/util/statistics.h"
#include "formats/subject/model_file.h"

namespace mc {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string Percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f %%", 100.0 * fraction);
  return text;
}

const InputFile* FileOfKind(const TrialInputs& inputs, FileKind kind) {
  for (const InputFile& file : inputs.files) {
    if (file.kind == kind) return &file;
  }
  return nullptr;
}

void MarkerCounts(const LabelsData& labels, const std::optional<Model>& model,
                  TrialFigures* figures) {
  const int num_markers = labels.num_markers();
  const int64_t num_frames = labels.num_frames;
  int64_t measured_total = 0, predicted_total = 0;
  for (int m = 0; m < num_markers; ++m) {
    MarkerFigures marker;
    marker.name = labels.marker_names[m];
    marker.link = model ? model->FindMarker(marker.name) : -1;
    if (marker.link >= 0) marker.link = model->marker(marker.link).link;
    int64_t last_measured = -1;
    for (int64_t t = 0; t < num_frames; ++t) {
      const uint8_t flags = labels.flags[labels.Slot(t, m)];
      if (flags & kLabelMeasured) {
        ++marker.measured;
        if (last_measured >= 0 && t - last_measured > 1) {
          ++marker.gaps;
          marker.longest_gap = std::max(marker.longest_gap, t - last_measured - 1);
        }
        last_measured = t;
      } else if (flags & kLabelPredicted) {
        ++marker.predicted;
      } else {
        ++marker.missing;
      }
    }
    measured_total += marker.measured;
    predicted_total += marker.predicted;
    figures->gaps += marker.gaps;
    figures->markers.push_back(std::move(marker));
  }
  const double slots = static_cast<double>(std::max<int64_t>(1, num_frames * num_markers));
  figures->measured_fraction = measured_total / slots;
  figures->predicted_fraction = predicted_total / slots;

  std::vector<int> order(num_markers);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return figures->markers[a].measured < figures->markers[b].measured;
  });
  for (int i = 0; i < std::min(5, num_markers); ++i) {
    if (figures->markers[order[i]].measured < num_frames)
      figures->worst_markers.push_back(order[i]);
  }
  for (const MarkerFigures& marker : figures->markers) {
    if (marker.measured == 0) {
      figures->warnings.push_back("marker " + marker.name + " is never measured");
    } else if (marker.measured < num_frames / 2) {
      figures->warnings.push_back("marker " + marker.name + " is measured in only " +
                                  Percent(static_cast<double>(marker.measured) / num_frames) +
                                  " of the frames");
    }
    if (model && marker.link < 0) {
      figures->warnings.push_back("marker " + marker.name +
                                  " is not in the subject model (drawn grey)");
    }
  }
}

// RMS distance between the labeled (measured) markers and the labeler's
// tracking pose's markers: how well the labels fit the subject it tracked.
void LabelResidual(const LabelsData& labels, const Model& model, TrialFigures* figures) {
  figures->label_residual_mm.assign(labels.num_frames, kNaN);
  std::vector<int> model_marker(labels.num_markers());
  for (int m = 0; m < labels.num_markers(); ++m) {
    model_marker[m] = model.FindMarker(labels.marker_names[m]);
  }
  KinematicsData data(model);
  for (int64_t t = 0; t < labels.num_frames; ++t) {
    const Eigen::Map<const Eigen::VectorXd> q(&labels.tracking_pose[t * labels.tracking_dof],
                                              labels.tracking_dof);
    if (!q.allFinite()) continue;
    ForwardKinematics(model, q, &data);
    double sum = 0;
    int count = 0;
    for (int m = 0; m < labels.num_markers(); ++m) {
      if (model_marker[m] < 0 || !(labels.flags[labels.Slot(t, m)] & kLabelMeasured)) continue;
      sum += (labels.Position(t, m) - data.marker_in_world[model_marker[m]]).squaredNorm();
      ++count;
    }
    if (count > 0) figures->label_residual_mm[t] = static_cast<float>(1e3 * std::sqrt(sum / count));
  }
}

void PointFigures(const PointsData& points, TrialFigures* figures) {
  const int64_t num_frames = points.num_frames();
  figures->num_points.assign(num_frames, 0);
  figures->point_residual_px.assign(num_frames, kNaN);
  std::vector<float> residuals;
  for (int64_t t = 0; t < num_frames; ++t) {
    const IndexRange range = points.Points(t);
    figures->num_points[t] = static_cast<int>(range.size());
    residuals.assign(points.residual_px.begin() + range.begin,
                     points.residual_px.begin() + range.end);
    std::erase_if(residuals, [](float r) { return !std::isfinite(r); });
    if (residuals.empty()) continue;
    figures->point_residual_px[t] = MedianInPlace(std::span<float>(residuals));
  }
}

// Each ray's centroid against its point projected into the ray's camera.
void Reprojection(const PointsData& points, const CentroidsData& centroids,
                  const Calibration& calibration, TrialFigures* figures) {
  const int num_cameras = static_cast<int>(figures->camera_ids.size());
  std::vector<double> sum(num_cameras, 0.0);
  std::vector<int64_t> count(num_cameras, 0);
  // points' camera index -> (centroids' camera, calibration camera, figures' camera)
  struct CameraMap {
    int centroids = -1, calibration = -1, figures = -1;
  };
  std::vector<CameraMap> map(points.num_cameras());
  for (int c = 0; c < points.num_cameras(); ++c) {
    const std::string& id = points.camera_ids[c];
    const auto found = std::find(centroids.camera_ids.begin(), centroids.camera_ids.end(), id);
    if (found != centroids.camera_ids.end()) {
      map[c].centroids = static_cast<int>(found - centroids.camera_ids.begin());
    }
    map[c].calibration = calibration.FindCamera(id);
    const auto in_figures = std::find(figures->camera_ids.begin(), figures->camera_ids.end(), id);
    if (in_figures != figures->camera_ids.end()) {
      map[c].figures = static_cast<int>(in_figures - figures->camera_ids.begin());
    }
  }
  for (int64_t t = 0; t < points.num_frames(); ++t) {
    const IndexRange frame_points = points.Points(t);
    for (int64_t p = frame_points.begin; p < frame_points.end; ++p) {
      const IndexRange rays = points.Rays(p);
      for (int64_t r = rays.begin; r < rays.end; ++r) {
        const CameraMap& camera = map[points.ray_camera[r]];
        if (camera.centroids < 0 || camera.calibration < 0 || camera.figures < 0) continue;
        const std::span<const Centroid> blobs = centroids.Range(t, camera.centroids);
        const int32_t index = points.ray_centroid[r];
        if (index < 0 || index >= static_cast<int32_t>(blobs.size())) continue;
        Eigen::Vector2d pixel;
        if (!ProjectToPixel(calibration.cameras[camera.calibration], points.position[p], &pixel)) {
          continue;
        }
        sum[camera.figures] +=
            (pixel - Eigen::Vector2d(blobs[index].x, blobs[index].y)).squaredNorm();
        ++count[camera.figures];
      }
    }
  }
  figures->camera_reprojection_rms_px.assign(num_cameras, std::numeric_limits<double>::quiet_NaN());
  figures->camera_rays = count;
  for (int c = 0; c < num_cameras; ++c) {
    if (count[c] > 0) figures->camera_reprojection_rms_px[c] = std::sqrt(sum[c] / count[c]);
  }
}

}  // namespace

TrialFigures ComputeTrialFigures(const TrialInputs& inputs) {
  TrialFigures figures;
  figures.num_frames = inputs.num_frames();
  figures.frame_rate_hz = inputs.trial.frame_rate_hz;
  const std::string& first = inputs.files.front().path;
  for (size_t t = 1; t < inputs.trial.frame_index.size(); ++t) {
    figures.dropped_frames += inputs.trial.frame_index[t] - inputs.trial.frame_index[t - 1] - 1;
  }
  if (figures.dropped_frames > 0) {
    figures.warnings.push_back(std::to_string(figures.dropped_frames) +
                               " frames dropped in the recording (gaps in /frame_index)");
  }
  // The warnings the stages recorded in their provenance (notes "warning: ...").
  for (const InputFile& file : inputs.files) {
    for (const std::string& note : file.provenance.notes) {
      constexpr std::string_view kWarning = "warning: ";
      if (note.rfind(kWarning, 0) != 0) continue;
      const std::string creator =
          file.provenance.creator.empty() ? file.path : file.provenance.creator;
      figures.warnings.push_back(creator + ": " + note.substr(kWarning.size()));
    }
  }
  if (!inputs.trial.calibration_yaml.empty()) {
    figures.calibration =
        ParseCalibrationYaml(inputs.trial.calibration_yaml, first + ": /calibration");
  }
  if (!inputs.trial.model_yaml.empty()) {
    figures.model = ParseModelYaml(inputs.trial.model_yaml, first + ": /model");
  }

  // Cameras: the calibration's, else the centroids' or points' ids.
  if (figures.calibration) {
    for (const Camera& camera : figures.calibration->cameras)
      figures.camera_ids.push_back(camera.id);
  } else if (inputs.centroids) {
    figures.camera_ids = inputs.centroids->camera_ids;
  } else if (inputs.points) {
    figures.camera_ids = inputs.points->camera_ids;
  }
  figures.num_cameras = static_cast<int>(figures.camera_ids.size());

  const std::string no_labels =
      "needs a labels file (*.labels.h5, from mc-label or mc-import); none was given";
  const std::string no_pose = "needs a pose file (*.pose.h5, from mc-solve); none was given";
  if (inputs.labels) {
    MarkerCounts(*inputs.labels, figures.model, &figures);
    figures.num_unlabeled.resize(inputs.labels->num_frames);
    for (int64_t t = 0; t < inputs.labels->num_frames; ++t) {
      figures.num_unlabeled[t] = static_cast<int>(inputs.labels->Unlabeled(t).size());
    }
    if (!figures.model) {
      figures.missing[kSectionLabelResidual] =
          "needs the subject model (/model), which no input carries";
    } else if (inputs.labels->tracking_dof != figures.model->num_dof()) {
      figures.missing[kSectionLabelResidual] =
          inputs.labels->tracking_dof == 0
              ? "needs the labeler's tracking pose (/labels/tracking_pose), which " +
                    FileOfKind(inputs, FileKind::kLabels)->path + " does not keep"
              : "the tracking pose of " + FileOfKind(inputs, FileKind::kLabels)->path + " has " +
                    std::to_string(inputs.labels->tracking_dof) + " coordinates, the model " +
                    std::to_string(figures.model->num_dof());
    } else {
      LabelResidual(*inputs.labels, *figures.model, &figures);
    }
  } else {
    figures.missing[kSectionMarkers] = no_labels;
    figures.missing[kSectionTimeline] = no_labels;
    figures.missing[kSectionLabelResidual] = no_labels;
  }
  if (!inputs.labels && !inputs.points) {
    figures.missing[kSectionPoints] =
        "needs a labels file (*.labels.h5) or a points file (*.m3d.h5); none was given";
  }

  if (inputs.pose) {
    const PoseData& pose = *inputs.pose;
    figures.ik_rms_mm.resize(pose.num_frames);
    figures.ik_max_mm.resize(pose.num_frames);
    for (int t = 0; t < pose.num_frames; ++t) {
      const bool failed = pose.status[t] & kPoseFailed;
      figures.failed_poses += failed;
      figures.ik_rms_mm[t] = failed ? kNaN : 1e3f * pose.residual_rms_m[t];
      figures.ik_max_mm[t] = failed ? kNaN : 1e3f * pose.residual_max_m[t];
    }
    if (figures.failed_poses > 0) {
      figures.warnings.push_back(std::to_string(figures.failed_poses) +
                                 " frames without a usable pose (mc-solve failed there)");
    }
    if (!figures.model) {
      figures.missing[kSectionSkeleton] =
          "needs the subject model (/model), which no input carries";
    } else if (figures.model->num_dof() != pose.num_coordinates()) {
      figures.missing[kSectionSkeleton] = "the pose has " + std::to_string(pose.num_coordinates()) +
                                          " coordinates, the model " +
                                          std::to_string(figures.model->num_dof());
    }
  } else {
    figures.missing[kSectionSkeleton] = no_pose;
    figures.missing[kSectionIkResidual] = no_pose;
    figures.missing[kSectionJointAngles] = no_pose;
  }

  if (inputs.centroids) {
    const CentroidsData& centroids = *inputs.centroids;
    figures.centroid_counts.assign(figures.num_cameras, std::vector<int>(figures.num_frames, 0));
    figures.camera_missing_frames.assign(figures.num_cameras, 0);
    for (int c = 0; c < centroids.num_cameras(); ++c) {
      const auto found =
          std::find(figures.camera_ids.begin(), figures.camera_ids.end(), centroids.camera_ids[c]);
      if (found == figures.camera_ids.end()) continue;
      const int index = static_cast<int>(found - figures.camera_ids.begin());
      for (int64_t t = 0; t < figures.num_frames; ++t) {
        figures.centroid_counts[index][t] = static_cast<int>(centroids.Indices(t, c).size());
        figures.camera_missing_frames[index] += centroids.Status(t, c) != FrameStatus::kOk;
      }
    }
    for (int c = 0; c < figures.num_cameras; ++c) {
      if (figures.camera_missing_frames[c] > 0) {
        figures.warnings.push_back("camera " + figures.camera_ids[c] + ": " +
                                   std::to_string(figures.camera_missing_frames[c]) +
                                   " frames missing or incomplete");
      }
      const auto& counts = figures.centroid_counts[c];
      if (std::all_of(counts.begin(), counts.end(), [](int n) { return n == 0; })) {
        figures.warnings.push_back("camera " + figures.camera_ids[c] + " saw no centroid at all");
      }
    }
  } else {
    figures.missing[kSectionCentroids] =
        "needs a centroids file (*.c2d.h5, from mc-centroid); none was given";
  }

  if (inputs.points) {
    PointFigures(*inputs.points, &figures);
    if (!inputs.centroids) {
      figures.missing[kSectionReprojection] =
          "per-camera errors need the centroids file (*.c2d.h5) the points were made from";
    } else if (!figures.calibration) {
      figures.missing[kSectionReprojection] =
          "per-camera errors need the calibration (/calibration), which no input carries";
    } else {
      Reprojection(*inputs.points, *inputs.centroids, *figures.calibration, &figures);
    }
  } else {
    figures.missing[kSectionReprojection] =
        "needs a points file (*.m3d.h5, from mc-triangulate); none was given";
  }
  if (!figures.calibration) {
    figures.missing[kSectionCameras] =
        "needs the camera calibration (/calibration), which no input carries";
  }
  return figures;
}

}  // namespace mc
