#include "tools/mc-report/viewer_data.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/kinematics/kinematics.h"
#include "core/util/json_text.h"

namespace mc {
namespace {

int16_t ToMm(double metres) {
  if (!std::isfinite(metres)) return kMissingMm;
  return static_cast<int16_t>(std::clamp(std::lround(1e3 * metres), -32767L, 32767L));
}

void AppendMm(const Eigen::Vector3d& p, std::vector<int16_t>* out) {
  const bool finite = p.allFinite();
  for (int k = 0; k < 3; ++k) out->push_back(finite ? ToMm(p[k]) : kMissingMm);
}

std::string Vec3(const Eigen::Vector3d& v) {
  return "[" + JsonNumber(v.x(), 6) + "," + JsonNumber(v.y(), 6) + "," + JsonNumber(v.z(), 6) + "]";
}

template <typename T, typename F>
std::string JsonArray(const std::vector<T>& values, F to_json) {
  std::string out = "[";
  for (size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ",";
    out += to_json(values[i]);
  }
  return out + "]";
}

std::string Strings(const std::vector<std::string>& values) {
  return JsonArray(values, [](const std::string& s) { return JsonString(s); });
}

// The bounding box of the finite points, grown by `bounds`.
struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = -min;
  void Add(const Eigen::Vector3d& p) {
    if (!p.allFinite()) return;
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  bool valid() const { return (min.array() <= max.array()).all(); }
};

std::string CamerasJson(const Calibration& calibration, double depth) {
  std::string out = "[";
  for (size_t c = 0; c < calibration.cameras.size(); ++c) {
    const Camera& camera = calibration.cameras[c];
    const CameraIntrinsics& k = camera.intrinsics;
    // The image's corners on the plane `depth` in front of the camera
    // (pinhole; distortion does not matter at this scale).
    std::string corners = "[";
    const double u[4] = {-0.5, camera.width - 0.5, camera.width - 0.5, -0.5};
    const double v[4] = {-0.5, -0.5, camera.height - 0.5, camera.height - 0.5};
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d in_camera((u[i] - k.cx) / k.fx * depth, (v[i] - k.cy) / k.fy * depth,
                                      depth);
      corners += (i > 0 ? "," : "") + Vec3(camera.world_from_camera * in_camera);
    }
    corners += "]";
    out += (c > 0 ? "," : "");
    out += "{\"id\":" + JsonString(camera.id) + ",\"center\":" + Vec3(camera.CenterInWorld()) +
           ",\"corners\":" + corners + ",\"width\":" + std::to_string(camera.width) +
           ",\"height\":" + std::to_string(camera.height) + "}";
  }
  return out + "]";
}

// Indices of the rotational coordinates to plot first: hinge joints (knees,
// elbows, ankles...), then the others, up to six.
std::vector<int> ChosenCoordinates(const std::vector<int>& rotational, const Model* model) {
  std::vector<int> chosen;
  if (model) {
    for (size_t i = 0; i < rotational.size() && chosen.size() < 6; ++i) {
      const Dof& dof = model->dof(rotational[i]);
      if (model->link(dof.link).joint.type == JointType::kHinge) chosen.push_back(i);
    }
  }
  for (size_t i = 0; i < rotational.size() && chosen.size() < 6; ++i) {
    if (std::find(chosen.begin(), chosen.end(), static_cast<int>(i)) == chosen.end()) {
      chosen.push_back(i);
    }
  }
  return chosen;
}

}  // namespace

std::string BuildViewerData(const TrialInputs& inputs, const TrialFigures& figures,
                            BlobWriter* blob) {
  const int64_t num_frames = figures.num_frames;
  Box box;
  std::string json = "{\"trial\":" + JsonString(inputs.trial_name) +
                     ",\"frames\":" + std::to_string(num_frames) +
                     ",\"rate_hz\":" + JsonNumber(figures.frame_rate_hz) + ",\"frame_index\":" +
                     blob->Add(std::span<const int32_t>(std::vector<int32_t>(
                         inputs.trial.frame_index.begin(), inputs.trial.frame_index.end())));
  json += ",\"up\":" + JsonString(figures.calibration ? figures.calibration->up_axis : "z");

  if (inputs.labels) {
    const LabelsData& labels = *inputs.labels;
    std::vector<int16_t> position;
    position.reserve(labels.position.size());
    std::vector<uint8_t> state(labels.flags.size());
    for (int64_t t = 0; t < num_frames; ++t) {
      for (int m = 0; m < labels.num_markers(); ++m) {
        const int64_t slot = labels.Slot(t, m);
        const Eigen::Vector3d p = labels.Position(t, m);
        const uint8_t flags = labels.flags[slot];
        state[slot] = !p.allFinite()              ? 0
                      : (flags & kLabelMeasured)  ? 1
                      : (flags & kLabelPredicted) ? 2
                                                  : 0;
        AppendMm(state[slot] ? p : Eigen::Vector3d::Constant(NAN), &position);
        if (state[slot]) box.Add(p);
      }
    }
    std::vector<int> links;
    for (const MarkerFigures& marker : figures.markers) links.push_back(marker.link);
    json += ",\"markers\":{\"names\":" + Strings(labels.marker_names) +
            ",\"link\":" + JsonArray(links, [](int l) { return std::to_string(l); }) +
            ",\"position\":" + blob->Add(std::span<const int16_t>(position)) +
            ",\"state\":" + blob->Add(std::span<const uint8_t>(state)) + "}";
  }

  // Points without a label (from the labels file), else every point.
  if (inputs.labels || inputs.points) {
    std::vector<int32_t> offsets(num_frames + 1, 0);
    std::vector<int16_t> position;
    for (int64_t t = 0; t < num_frames; ++t) {
      const IndexRange range =
          inputs.labels ? inputs.labels->Unlabeled(t) : inputs.points->Points(t);
      for (int64_t i = range.begin; i < range.end; ++i) {
        const Eigen::Vector3d& p =
            inputs.labels ? inputs.labels->unlabeled_position[i] : inputs.points->position[i];
        AppendMm(p, &position);
      }
      offsets[t + 1] = static_cast<int32_t>(position.size() / 3);
    }
    json += ",\"points\":{\"kind\":" + JsonString(inputs.labels ? "unlabeled" : "all") +
            ",\"offsets\":" + blob->Add(std::span<const int32_t>(offsets)) +
            ",\"position\":" + blob->Add(std::span<const int16_t>(position)) + "}";
  }

  const Model* model = figures.model ? &*figures.model : nullptr;
  if (model) {
    std::vector<std::string> names;
    std::vector<int> parents;
    for (const Link& link : model->links()) {
      names.push_back(link.name);
      parents.push_back(link.parent);
    }
    json += ",\"links\":{\"names\":" + Strings(names) +
            ",\"parent\":" + JsonArray(parents, [](int p) { return std::to_string(p); }) + "}";
  }
  if (inputs.pose) {
    const PoseData& pose = *inputs.pose;
    if (model && !figures.missing.contains(kSectionSkeleton)) {
      KinematicsData data(*model);
      std::vector<int16_t> position;
      position.reserve(num_frames * model->num_links() * 3);
      for (int t = 0; t < pose.num_frames; ++t) {
        const Eigen::Map<const Eigen::VectorXd> q(pose.Q(t).data(), pose.num_coordinates());
        const bool usable = q.allFinite() && !(pose.status[t] & kPoseFailed);
        if (usable) ForwardKinematics(*model, q, &data);
        for (int l = 0; l < model->num_links(); ++l) {
          AppendMm(usable ? data.link_origin_in_world[l] : Eigen::Vector3d::Constant(NAN),
                   &position);
          if (usable) box.Add(data.link_origin_in_world[l]);
        }
      }
      json += ",\"skeleton\":{\"position\":" + blob->Add(std::span<const int16_t>(position)) + "}";
    }
    // Joint angles (rotational coordinates), degrees.
    std::vector<int> rotational;
    for (int i = 0; i < pose.num_coordinates(); ++i) {
      const bool is_rotation = model && model->num_dof() == pose.num_coordinates()
                                   ? model->dof(i).rotational
                                   : !pose.coordinate_names[i].ends_with(".tx") &&
                                         !pose.coordinate_names[i].ends_with(".ty") &&
                                         !pose.coordinate_names[i].ends_with(".tz");
      if (is_rotation) rotational.push_back(i);
    }
    std::vector<float> degrees;
    degrees.reserve(num_frames * rotational.size());
    for (int t = 0; t < pose.num_frames; ++t) {
      for (int i : rotational) degrees.push_back(static_cast<float>(pose.Q(t)[i] * 180.0 / M_PI));
    }
    std::vector<std::string> names;
    for (int i : rotational) names.push_back(pose.coordinate_names[i]);
    const Model* hinge_model =
        model && model->num_dof() == pose.num_coordinates() ? model : nullptr;
    json += ",\"coordinates\":{\"names\":" + Strings(names) +
            ",\"deg\":" + blob->Add(std::span<const float>(degrees)) + ",\"chosen\":" +
            JsonArray(ChosenCoordinates(rotational, hinge_model),
                      [](int i) { return std::to_string(i); }) +
            "}";
  }

  if (!box.valid() && inputs.points) {
    for (const Eigen::Vector3d& p : inputs.points->position) box.Add(p);
  }
  if (figures.calibration && figures.calibration->has_capture_volume) {
    json += ",\"volume\":{\"min\":" + Vec3(figures.calibration->volume_min) +
            ",\"max\":" + Vec3(figures.calibration->volume_max) + ",\"source\":\"calibration\"}";
  } else if (box.valid()) {
    json += ",\"volume\":{\"min\":" + Vec3(box.min) + ",\"max\":" + Vec3(box.max) +
            ",\"source\":\"data\"}";
  }
  if (figures.calibration) {
    double diagonal = 3.0;
    if (figures.calibration->has_capture_volume) {
      diagonal = (figures.calibration->volume_max - figures.calibration->volume_min).norm();
    } else if (box.valid()) {
      diagonal = (box.max - box.min).norm();
    }
    json += ",\"cameras\":" + CamerasJson(*figures.calibration, std::max(0.2, 0.08 * diagonal));
  }

  // Plots.
  auto series = [&](const char* name, const std::vector<float>& values) {
    if (!values.empty())
      json += std::string(",\"") + name + "\":" + blob->Add(std::span<const float>(values));
  };
  json += ",\"series\":{\"_\":0";
  series("label_residual_mm", figures.label_residual_mm);
  series("ik_rms_mm", figures.ik_rms_mm);
  series("ik_max_mm", figures.ik_max_mm);
  series("point_residual_px", figures.point_residual_px);
  if (!figures.num_points.empty()) {
    json += ",\"num_points\":" + blob->Add(std::span<const int32_t>(std::vector<int32_t>(
                                     figures.num_points.begin(), figures.num_points.end())));
  }
  json += "}";
  json += ",\"camera_ids\":" + Strings(figures.camera_ids);
  if (!figures.centroid_counts.empty()) {
    std::vector<uint16_t> counts;
    counts.reserve(figures.num_cameras * num_frames);
    for (const std::vector<int>& camera : figures.centroid_counts) {
      for (int n : camera) counts.push_back(static_cast<uint16_t>(std::min(n, 65535)));
    }
    json += ",\"centroid_counts\":" + blob->Add(std::span<const uint16_t>(counts));
  }
  if (!figures.camera_reprojection_rms_px.empty()) {
    json +=
        ",\"camera_reprojection_rms_px\":" +
        JsonArray(figures.camera_reprojection_rms_px, [](double v) { return JsonNumber(v, 4); }) +
        ",\"camera_rays\":" +
        JsonArray(figures.camera_rays, [](int64_t n) { return std::to_string(n); });
  }
  if (figures.calibration_report) {
    // In the trial's camera order; NaN (null) for cameras the report lacks.
    std::vector<double> rms, coverage;
    for (const std::string& id : figures.camera_ids) {
      double r = NAN, k = NAN;
      for (const CalibrationReportCamera& camera : figures.calibration_report->cameras) {
        if (camera.id == id) r = camera.rms_px, k = 100 * camera.coverage;
      }
      rms.push_back(r);
      coverage.push_back(k);
    }
    json += ",\"calibration_report\":{\"rms_px\":" +
            JsonArray(rms, [](double v) { return JsonNumber(v, 4); }) +
            ",\"coverage_pct\":" + JsonArray(coverage, [](double v) { return JsonNumber(v, 4); }) +
            "}";
  }
  json += ",\"missing\":{";
  bool first = true;
  for (const auto& [section, text] : figures.missing) {
    json += (first ? "" : ",") + JsonString(section) + ":" + JsonString(text);
    first = false;
  }
  json += "}}";
  return json;
}

}  // namespace mc
