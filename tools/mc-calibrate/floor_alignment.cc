#include "tools/mc-calibrate/floor_alignment.h"

#include <Eigen/SVD>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>

#include "core/geometry/rigid_fit.h"
#include "core/util/error.h"

namespace mc {
namespace {

struct StaticPoint {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  Eigen::Vector3d Mean() const { return sum / count; }
};

double FitRms(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
              const Rigid3d& b_from_a) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (b_from_a * a[i] - b[i]).squaredNorm();
  return std::sqrt(sum / a.size());
}

// The points of one frame: seeded by pairs of rays, supported by every
// camera with a blob near the seed's projection.
std::vector<Eigen::Vector3d> FramePoints(const CentroidsData& trial, int64_t frame,
                                         const std::vector<Camera>& cameras,
                                         const std::vector<int>& camera_of,
                                         const FloorAlignmentOptions& options) {
  std::vector<std::vector<Eigen::Vector2d>> blobs(trial.num_cameras());
  std::vector<std::vector<Ray>> rays(trial.num_cameras());
  for (int c = 0; c < trial.num_cameras(); ++c) {
    if (camera_of[c] < 0 || trial.Status(frame, c) != FrameStatus::kOk) continue;
    for (const Centroid& centroid : trial.Range(frame, c)) {
      Ray ray;
      const Eigen::Vector2d pixel(centroid.x, centroid.y);
      if (!PixelToRay(cameras[camera_of[c]], pixel, &ray)) continue;
      blobs[c].push_back(pixel);
      rays[c].push_back(ray);
    }
  }
  std::vector<Eigen::Vector3d> points;
  std::vector<Ray> support;
  for (int a = 0; a < trial.num_cameras(); ++a) {
    for (int b = a + 1; b < trial.num_cameras(); ++b) {
      for (const Ray& ra : rays[a]) {
        for (const Ray& rb : rays[b]) {
          double s, t;
          if (!ClosestPointsOfRays(ra, rb, &s, &t) || s <= 0 || t <= 0) continue;
          const Eigen::Vector3d pa = ra.origin + s * ra.direction;
          const Eigen::Vector3d pb = rb.origin + t * rb.direction;
          if ((pa - pb).norm() > options.max_ray_distance_m) continue;
          const Eigen::Vector3d seed = 0.5 * (pa + pb);
          bool known = false;
          for (const auto& p : points) known |= (p - seed).norm() < 0.01;
          if (known) continue;
          support.clear();
          for (int c = 0; c < trial.num_cameras(); ++c) {
            if (camera_of[c] < 0) continue;
            Eigen::Vector2d pixel;
            if (!ProjectToPixel(cameras[camera_of[c]], seed, &pixel)) continue;
            int nearest = -1;
            double best = options.max_pixel_distance_px;
            for (size_t i = 0; i < blobs[c].size(); ++i) {
              const double d = (blobs[c][i] - pixel).norm();
              if (d < best) {
                best = d;
                nearest = static_cast<int>(i);
              }
            }
            if (nearest >= 0) support.push_back(rays[c][nearest]);
          }
          if (static_cast<int>(support.size()) < options.min_cameras) continue;
          Eigen::Vector3d point;
          if (IntersectRays(support.data(), static_cast<int>(support.size()), &point))
            points.push_back(point);
        }
      }
    }
  }
  return points;
}

}  // namespace

Rigid3d AlignToFloor(const CentroidsData& floor_trial, const std::string& trial_name,
                     const std::vector<Camera>& cameras, const FloorFrame& floor,
                     const FloorAlignmentOptions& options, FloorAlignmentSummary* summary) {
  std::vector<int> camera_of(floor_trial.num_cameras(), -1);
  for (int c = 0; c < floor_trial.num_cameras(); ++c) {
    for (size_t k = 0; k < cameras.size(); ++k) {
      if (cameras[k].id == floor_trial.camera_ids[c]) camera_of[c] = static_cast<int>(k);
    }
  }
  // Static points, averaged over evenly spread frames.
  std::vector<StaticPoint> found;
  const int64_t T = floor_trial.num_frames();
  const int64_t used = std::min<int64_t>(T, options.max_frames);
  for (int64_t i = 0; i < used; ++i) {
    const int64_t frame = used > 1 ? i * (T - 1) / (used - 1) : 0;
    for (const Eigen::Vector3d& p : FramePoints(floor_trial, frame, cameras, camera_of, options)) {
      StaticPoint* home = nullptr;
      for (StaticPoint& s : found) {
        if ((s.Mean() - p).norm() < 0.01) home = &s;
      }
      if (!home) {
        found.emplace_back();
        home = &found.back();
      }
      home->sum += p;
      ++home->count;
    }
  }
  std::vector<Eigen::Vector3d> points;
  for (const StaticPoint& s : found) {
    if (s.count * 2 >= used) points.push_back(s.Mean());  // seen in most frames
  }
  const int M = static_cast<int>(floor.markers.size());
  const int N = static_cast<int>(points.size());
  if (N < M) {
    throw InputError(
        trial_name, "",
        "found " + std::to_string(N) + " static markers; the floor frame has " + std::to_string(M),
        "check that the floor frame is in view of at least " + std::to_string(options.min_cameras) +
            " cameras and that the floor file lists its markers");
  }
  // Every injective assignment, pruned by pairwise distances (2 cm).
  std::vector<Eigen::Vector3d> targets;
  for (const FloorMarker& m : floor.markers) targets.push_back(m.position_in_world);
  std::vector<int> assignment(M, -1), best_assignment;
  std::vector<uint8_t> taken(N, 0);
  double best_rms = std::numeric_limits<double>::infinity();
  std::function<void(int)> search = [&](int m) {
    if (m == M) {
      std::vector<Eigen::Vector3d> chosen;
      for (int i : assignment) chosen.push_back(points[i]);
      const std::optional<RigidFit> fit = FitRigid(chosen, targets);
      const double rms = fit ? FitRms(chosen, targets, fit->ToRigid3d())
                             : std::numeric_limits<double>::infinity();  // collinear
      if (rms < best_rms) {
        best_rms = rms;
        best_assignment = assignment;
      }
      return;
    }
    for (int n = 0; n < N; ++n) {
      if (taken[n]) continue;
      bool consistent = true;
      for (int k = 0; k < m && consistent; ++k) {
        const double measured = (points[n] - points[assignment[k]]).norm();
        const double nominal = (targets[m] - targets[k]).norm();
        consistent = std::abs(measured - nominal) < 0.02;
      }
      if (!consistent) continue;
      taken[n] = 1;
      assignment[m] = n;
      search(m + 1);
      taken[n] = 0;
    }
  };
  search(0);
  if (best_assignment.empty() || best_rms > options.max_fit_rms_m) {
    char text[64];
    std::snprintf(text, sizeof(text), "%.1f mm", 1000 * best_rms);
    throw InputError(trial_name, "",
                     std::string("no ") + std::to_string(N) +
                         " static points match the floor frame's distances" +
                         (best_assignment.empty() ? "" : std::string(" (best fit ") + text + ")"),
                     "check the floor file's marker positions against the frame that was "
                     "recorded, and the wand calibration");
  }
  std::vector<Eigen::Vector3d> chosen;
  for (int i : best_assignment) chosen.push_back(points[i]);
  const Rigid3d world_from_current = FitRigid(chosen, targets)->ToRigid3d();  // rms was finite
  if (summary) {
    summary->points_found = N;
    summary->markers_matched = M;
    summary->fit_rms_mm = 1000 * best_rms;
    summary->marker_in_current = chosen;
  }
  return world_from_current;
}

}  // namespace mc
