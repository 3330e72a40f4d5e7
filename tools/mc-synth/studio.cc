#include "tools/mc-synth/studio.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "core/kinematics/kinematics.h"
#include "core/util/options_check.h"

namespace mc {
namespace {

// The squared distance between segments [p0, p1] and [q0, q1].
double SegmentSegmentDistanceSquared(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                     const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a < 1e-18 && e < 1e-18) return r.squaredNorm();
  if (a < 1e-18) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e < 1e-18) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).squaredNorm();
}

// A generator per (seed, frame, stream): results do not depend on threads.
std::mt19937_64 FrameRng(uint64_t seed, int frame, uint64_t stream) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                    static_cast<uint32_t>(frame), static_cast<uint32_t>(stream)};
  return std::mt19937_64(seq);
}

}  // namespace

void StudioOptions::Validate() const {
  Require(centroid_noise_px >= 0, "StudioOptions", "centroid_noise_px", "must be >= 0");
  Require(marker_diameter_m > 0, "StudioOptions", "marker_diameter_m", "must be > 0");
  Require(dropout_rate >= 0 && dropout_rate < 1, "StudioOptions", "dropout_rate",
          "must be in [0, 1)");
  Require(ghost_rate >= 0, "StudioOptions", "ghost_rate", "must be >= 0");
  Require(ghost_point_rate >= 0, "StudioOptions", "ghost_point_rate", "must be >= 0");
  Require(merge_factor >= 0, "StudioOptions", "merge_factor", "must be >= 0");
  Require(missing_camera_frame_rate >= 0 && missing_camera_frame_rate < 1, "StudioOptions",
          "missing_camera_frame_rate", "must be in [0, 1)");
  Require(skin_slide_m >= 0, "StudioOptions", "skin_slide_m", "must be >= 0");
  Require(label_noise_m >= 0, "StudioOptions", "label_noise_m", "must be >= 0");
  Require(min_cameras >= 2, "StudioOptions", "min_cameras",
          "must be >= 2 (one ray fixes no 3D point)");
}

Model PerturbMarkers(const Model& model, double sd_m, uint64_t seed) {
  Model perturbed = model;
  if (sd_m <= 0) return perturbed;
  std::mt19937_64 rng(seed ^ 0x5eed5eedULL);
  std::normal_distribution<double> noise(0.0, sd_m);
  for (int m = 0; m < perturbed.num_markers(); ++m) {
    perturbed.mutable_marker(m).marker_in_link +=
        Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
  return perturbed;
}

Studio::Studio(const Model& truth_model, std::vector<Camera> cameras, const StudioOptions& options,
               Eigen::Vector3d volume_min, Eigen::Vector3d volume_max)
    : model_(truth_model),
      cameras_(std::move(cameras)),
      options_(options),
      volume_min_(volume_min),
      volume_max_(volume_max) {
  options_.Validate();
}

bool Studio::Occluded(const std::vector<Eigen::Vector3d>& capsule_start,
                      const std::vector<Eigen::Vector3d>& capsule_end, const Eigen::Vector3d& from,
                      const Eigen::Vector3d& to) const {
  for (int l = 0; l < model_.num_links(); ++l) {
    const double radius = model_.link(l).capsule.radius;
    if (radius <= 0) continue;
    if (SegmentSegmentDistanceSquared(from, to, capsule_start[l], capsule_end[l]) <
        radius * radius) {
      return true;
    }
  }
  return false;
}

FrameObservation Studio::Observe(int frame, const Eigen::VectorXd& q) const {
  const int num_markers = model_.num_markers();
  const int num_cameras = static_cast<int>(cameras_.size());
  FrameObservation obs;

  KinematicsData data(model_);
  ForwardKinematics(model_, q, &data);
  obs.marker_in_world.resize(num_markers);
  for (int m = 0; m < num_markers; ++m) obs.marker_in_world[m] = data.marker_in_world[m];
  std::vector<Eigen::Vector3d> capsule_start(model_.num_links()), capsule_end(model_.num_links());
  for (int l = 0; l < model_.num_links(); ++l) {
    const Rigid3d world_from_link(data.world_from_link_rotation[l], data.link_origin_in_world[l]);
    capsule_start[l] = world_from_link * model_.link(l).capsule.start;
    capsule_end[l] = world_from_link * model_.link(l).capsule.end;
  }

  const double marker_radius = options_.marker_diameter_m / 2;
  obs.camera_missing.assign(num_cameras, 0);
  obs.projections.assign(num_cameras, {});
  obs.blobs.assign(num_cameras, {});
  for (int c = 0; c < num_cameras; ++c) {
    const Camera& camera = cameras_[c];
    std::mt19937_64 rng = FrameRng(options_.seed, frame, 1 + c);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::normal_distribution<double> noise(0, options_.centroid_noise_px);
    if (uniform(rng) < options_.missing_camera_frame_rate) obs.camera_missing[c] = 1;

    const Rigid3d camera_from_world = camera.camera_from_world();
    const Eigen::Vector3d centre = camera.CenterInWorld();
    auto& projections = obs.projections[c];
    projections.resize(num_markers);
    for (int m = 0; m < num_markers; ++m) {
      Projection& p = projections[m];
      p.marker = m;
      const Eigen::Vector3d x = obs.marker_in_world[m];
      const Eigen::Vector3d x_in_camera = camera_from_world * x;
      if (!ProjectCameraPoint(camera.intrinsics, x_in_camera, &p.pixel)) continue;
      p.radius_px = camera.intrinsics.fx * marker_radius / x_in_camera.z();
      bool visible = camera.InImage(p.pixel);
      if (visible && options_.body_occlusion) {
        // Stop short of the marker by its radius: the ray must not hit the
        // marker's own support, only the body in front of it.
        const Eigen::Vector3d toward = (x - centre).normalized();
        visible = !Occluded(capsule_start, capsule_end, centre, x - 1.5 * marker_radius * toward);
      }
      // Draw the dropout for every marker so that the stream of random numbers
      // does not depend on visibility.
      const bool dropped = uniform(rng) < options_.dropout_rate;
      p.visible = visible && !dropped && !obs.camera_missing[c];
    }
    if (obs.camera_missing[c]) continue;

    // Blobs: visible markers, merged where they overlap; then ghosts.
    std::vector<int> visible;
    for (int m = 0; m < num_markers; ++m) {
      if (projections[m].visible) visible.push_back(m);
    }
    std::vector<int> group(visible.size());
    std::iota(group.begin(), group.end(), 0);
    std::function<int(int)> root = [&](int i) {
      return group[i] == i ? i : group[i] = root(group[i]);
    };
    for (size_t i = 0; i < visible.size(); ++i) {
      for (size_t j = i + 1; j < visible.size(); ++j) {
        const Projection& a = projections[visible[i]];
        const Projection& b = projections[visible[j]];
        if ((a.pixel - b.pixel).norm() < options_.merge_factor * (a.radius_px + b.radius_px)) {
          group[root(static_cast<int>(j))] = root(static_cast<int>(i));
        }
      }
    }
    for (size_t i = 0; i < visible.size(); ++i) {
      if (root(static_cast<int>(i)) != static_cast<int>(i)) continue;
      // The merged blob's centre is the area-weighted mean of its members.
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      double weight = 0, area = 0;
      int members = 0;
      for (size_t j = 0; j < visible.size(); ++j) {
        if (root(static_cast<int>(j)) != static_cast<int>(i)) continue;
        const Projection& p = projections[visible[j]];
        const double w = p.radius_px * p.radius_px;
        sum += w * p.pixel;
        weight += w;
        area += w;
        ++members;
      }
      SimulatedBlob blob;
      blob.pixel = sum / weight + Eigen::Vector2d(noise(rng), noise(rng));
      blob.radius_px = std::sqrt(area);
      blob.marker = members == 1 ? visible[i] : -2;
      obs.blobs[c].push_back(blob);
    }
    std::poisson_distribution<int> ghosts(options_.ghost_rate * num_markers);
    const int num_ghosts = options_.ghost_rate > 0 ? ghosts(rng) : 0;
    for (int g = 0; g < num_ghosts; ++g) {
      SimulatedBlob blob;
      blob.pixel =
          Eigen::Vector2d(uniform(rng) * (camera.width - 1), uniform(rng) * (camera.height - 1));
      blob.radius_px = 1.0 + 2.0 * uniform(rng);
      blob.marker = -1;
      obs.blobs[c].push_back(blob);
    }
    // Detectors report blobs in raster order, not marker order.
    std::sort(obs.blobs[c].begin(), obs.blobs[c].end(), [](const auto& a, const auto& b) {
      return std::make_pair(a.pixel.y(), a.pixel.x()) < std::make_pair(b.pixel.y(), b.pixel.x());
    });
  }

  // Oracle points: the rays of each marker's own (unmerged) blobs.
  std::vector<Ray> rays;
  for (int m = 0; m < num_markers; ++m) {
    SimulatedPoint point;
    point.marker = m;
    rays.clear();
    for (int c = 0; c < num_cameras; ++c) {
      const auto& blobs = obs.blobs[c];
      for (int b = 0; b < static_cast<int>(blobs.size()); ++b) {
        if (blobs[b].marker != m) continue;
        Ray ray;
        if (!PixelToRay(cameras_[c], blobs[b].pixel, &ray)) continue;
        rays.push_back(ray);
        point.camera_blob.emplace_back(c, b);
      }
    }
    if (static_cast<int>(rays.size()) < options_.min_cameras) continue;
    if (!IntersectRays(rays.data(), static_cast<int>(rays.size()), &point.position)) continue;
    double sum_px = 0, sum_m = 0;
    for (size_t r = 0; r < rays.size(); ++r) {
      const auto [c, b] = point.camera_blob[r];
      Eigen::Vector2d pixel;
      if (ProjectToPixel(cameras_[c], point.position, &pixel)) {
        sum_px += (pixel - obs.blobs[c][b].pixel).squaredNorm();
      }
      const double d = DistanceToRay(rays[r], point.position);
      sum_m += d * d;
    }
    point.residual_px = std::sqrt(sum_px / rays.size());
    point.ray_distance_m = std::sqrt(sum_m / rays.size());
    obs.points.push_back(std::move(point));
  }
  std::mt19937_64 rng = FrameRng(options_.seed, frame, 0);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::poisson_distribution<int> ghost_points(options_.ghost_point_rate * num_markers);
  const int num_ghost_points = options_.ghost_point_rate > 0 ? ghost_points(rng) : 0;
  for (int g = 0; g < num_ghost_points; ++g) {
    SimulatedPoint point;
    for (int k = 0; k < 3; ++k) {
      point.position[k] = volume_min_[k] + uniform(rng) * (volume_max_[k] - volume_min_[k]);
    }
    point.residual_px = 0.5 * uniform(rng);
    point.marker = -1;
    obs.points.push_back(std::move(point));
  }
  std::shuffle(obs.points.begin(), obs.points.end(), rng);
  return obs;
}

}  // namespace mc
