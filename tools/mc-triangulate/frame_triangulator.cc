#include "tools/mc-triangulate/frame_triangulator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/error.h"
#include "core/util/statistics.h"

namespace mc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Points closer than this to a camera centre are not searched (m).
constexpr double kMinDepthM = 0.05;
// A candidate whose virtual marker gathered at least this many rays is
// trusted enough that its rays seed no further pairs.
constexpr int kSeedingSupport = 3;
// Gauss-Newton stops when a step is shorter than this (m; ~1/200 of the
// error of a 0.05 px ray at 4 m; the next iterate would move ~1e-12 m) or
// after so many.
constexpr double kStepToleranceM = 1e-6;
constexpr int kMaxIterations = 8;
// Rounds of refine / drop the worst ray / take the nearest rays a virtual
// marker gets to settle its set of rays.
constexpr int kMaxRounds = 6;

// Where the line origin + s * direction is inside the box [lo, hi] (slabs);
// false when it misses the box or the box lies behind the origin.
bool ClipToBox(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
               const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double* entry, double* exit) {
  double t0 = 0, t1 = kInfinity;
  for (int k = 0; k < 3; ++k) {
    if (direction[k] == 0) {
      if (origin[k] < lo[k] || origin[k] > hi[k]) return false;
      continue;
    }
    const double inverse = 1.0 / direction[k];
    double a = (lo[k] - origin[k]) * inverse, b = (hi[k] - origin[k]) * inverse;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  *entry = t0;
  *exit = t1;
  return true;
}

bool InBox(const Eigen::Vector3d& x, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
}

// A monotone stand-in for atan2(y, x) on [0, 4) ("diamond angle"): cheaper,
// and its derivative along the circle is 1 / (|cos| + |sin|)^2 <= 1, so a
// window of +-w radians of angle is covered by +-w of it.
float PseudoAngle(double x, double y) {
  if (y >= 0) return static_cast<float>(x >= 0 ? y / (x + y) : 1.0 - x / (y - x));
  return static_cast<float>(x < 0 ? 2.0 - y / (-x - y) : 3.0 + x / (x - y));
}

// Nodes per side of a camera's undistortion table, and the most Newton steps
// from its interpolated value (the table is accurate to ~1e-4 in normalized
// units for lens distortion like studio10's, so two steps reach ~1e-15).
constexpr int kTableNodes = 17;
constexpr int kMaxPolishSteps = 5;
// Only points of at most this many rays are tested as ghosts (every ray
// explained by a point with more rays): four or more stray or merged blobs
// meeting in one point are far rarer than real markers that test would risk.
constexpr int kGhostTestMaxRays = 3;

// The squared normalized radius at which the radial distortion folds over
// (InDistortionDomain turns false), by bisection; infinity when it does not
// fold within a radius of 10 (84 degrees off axis).
double FoldRadius2(const CameraIntrinsics& k) {
  const auto inside = [&](double u) {
    return InDistortionDomain(k, Eigen::Vector2d(std::sqrt(u), 0.0));
  };
  double lo = 0, hi = 100;
  if (inside(hi)) return kInfinity;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (inside(mid) ? lo : hi) = mid;
  }
  return lo;
}

void BuildUndistortionTable(TriangulationRig::CameraData* data) {
  const Camera& camera = data->camera;
  const CameraIntrinsics& k = camera.intrinsics;
  data->fold_radius2 = FoldRadius2(k);
  if (!k.HasDistortion()) return;
  // Distorted normalized coordinates of the image with a pixel of margin.
  const double x0 = (-1.5 - k.cx) / k.fx, x1 = (camera.width + 0.5 - k.cx) / k.fx;
  const double y0 = (-1.5 - k.cy) / k.fy, y1 = (camera.height + 0.5 - k.cy) / k.fy;
  data->table_n = kTableNodes;
  data->table_x0 = x0;
  data->table_y0 = y0;
  data->table_inverse_step_x = (kTableNodes - 1) / (x1 - x0);
  data->table_inverse_step_y = (kTableNodes - 1) / (y1 - y0);
  data->table.resize(kTableNodes * kTableNodes);
  for (int j = 0; j < kTableNodes; ++j) {
    for (int i = 0; i < kTableNodes; ++i) {
      const Eigen::Vector2d distorted(x0 + i / data->table_inverse_step_x,
                                      y0 + j / data->table_inverse_step_y);
      Eigen::Vector2d normalized;
      if (!Undistort(k, distorted, &normalized)) normalized.setConstant(std::nan(""));
      data->table[j * kTableNodes + i] = normalized;
    }
  }
}

// Undistortion from the camera's table: interpolation, then Newton steps on
// Distort. False when the point is off the table, a node is missing, or the
// steps do not converge (the caller falls back to mc::Undistort).
// mc::Distort with its Jacobian (core/geometry/camera.cc, OpenCV's model),
// here where the compiler can inline it: the undistortion calls it twice
// per centroid, and the out-of-line call's stores and reloads cost as much
// as the arithmetic. The undistortion tests hold the two to 1e-12.
inline void DistortInline(const CameraIntrinsics& k, double x, double y, double* dx, double* dy,
                          Eigen::Matrix2d* jacobian) {
  const double xx = x * x, yy = y * y, xy = x * y, r2 = xx + yy;
  const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  *dx = x * radial + 2.0 * k.p1 * xy + k.p2 * (r2 + 2.0 * xx);
  *dy = y * radial + k.p1 * (r2 + 2.0 * yy) + 2.0 * k.p2 * xy;
  const double slope = k.k1 + r2 * (2.0 * k.k2 + r2 * 3.0 * k.k3);  // d radial / d r2
  const double cross = 2.0 * xy * slope + 2.0 * k.p1 * x + 2.0 * k.p2 * y;
  (*jacobian)(0, 0) = radial + 2.0 * xx * slope + 2.0 * k.p1 * y + 6.0 * k.p2 * x;
  (*jacobian)(0, 1) = cross;
  (*jacobian)(1, 0) = cross;
  (*jacobian)(1, 1) = radial + 2.0 * yy * slope + 6.0 * k.p1 * y + 2.0 * k.p2 * x;
}

bool UndistortFromTable(const TriangulationRig::CameraData& data, const Eigen::Vector2d& distorted,
                        Eigen::Vector2d* normalized, Eigen::Matrix2d* jacobian) {
  if (data.table_n == 0) return false;
  const double u = (distorted.x() - data.table_x0) * data.table_inverse_step_x;
  const double v = (distorted.y() - data.table_y0) * data.table_inverse_step_y;
  if (!(u >= 0 && v >= 0 && u < data.table_n - 1 && v < data.table_n - 1)) return false;
  const int i = static_cast<int>(u), j = static_cast<int>(v);
  const double fu = u - i, fv = v - j;
  const Eigen::Vector2d* row = &data.table[j * data.table_n + i];
  Eigen::Vector2d x = (1 - fv) * ((1 - fu) * row[0] + fu * row[1]) +
                      fv * ((1 - fu) * row[data.table_n] + fu * row[data.table_n + 1]);
  if (!x.allFinite()) return false;
  const CameraIntrinsics& k = data.camera.intrinsics;
  // Newton steps on Distort(x) = distorted until a step is below 1e-7: from
  // an error e the next is ~e^2 (the distortion is smooth and its Jacobian
  // near 1), so the point is then exact to ~1e-15. The Jacobian is that of
  // the last evaluation, 1e-7 away: immaterial for measuring errors.
  double px = x.x(), py = x.y();
  Eigen::Matrix2d J;
  for (int step = 0; step < kMaxPolishSteps; ++step) {
    double dx, dy;
    DistortInline(k, px, py, &dx, &dy, &J);
    const double rx = dx - distorted.x(), ry = dy - distorted.y();
    const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    if (!(det > 0)) return false;
    const double inverse_det = 1.0 / det;
    const double delta_x = (J(1, 1) * rx - J(0, 1) * ry) * inverse_det;
    const double delta_y = (J(0, 0) * ry - J(1, 0) * rx) * inverse_det;
    px -= delta_x;
    py -= delta_y;
    if (step >= 1 && delta_x * delta_x + delta_y * delta_y < 1e-14) {
      if (!(px * px + py * py < data.fold_radius2)) return false;
      *normalized = Eigen::Vector2d(px, py);
      *jacobian = J;
      return true;
    }
  }
  return false;
}

}  // namespace

TriangulationRig::TriangulationRig(std::vector<Camera> cameras, const TriangulationParams& params)
    : params_(params) {
  MC_CHECK(params.min_cameras >= 2) << "min_cameras " << params.min_cameras;
  MC_CHECK(params.ray_tolerance_m > 0) << "ray_tolerance_m " << params.ray_tolerance_m;
  MC_CHECK(params.max_residual_px > 0) << "max_residual_px " << params.max_residual_px;
  MC_CHECK(params.max_residual_m >= 0) << "max_residual_m " << params.max_residual_m;
  MC_CHECK(params.min_ray_angle_rad >= 0 && params.min_ray_angle_rad < M_PI / 2)
      << "min_ray_angle_rad " << params.min_ray_angle_rad;
  MC_CHECK(params.camera_max_residual_px.empty() ||
           params.camera_max_residual_px.size() == cameras.size())
      << params.camera_max_residual_px.size() << " residual limits for " << cameras.size()
      << " cameras";
  for (double limit : params.camera_max_residual_px) MC_CHECK(limit > 0) << "limit " << limit;
  MC_CHECK(params.search_margin_m >= 0) << "search_margin_m " << params.search_margin_m;
  search_min_ = params.volume_min - Eigen::Vector3d::Constant(params.search_margin_m);
  search_max_ = params.volume_max + Eigen::Vector3d::Constant(params.search_margin_m);
  MC_CHECK(!params.has_volume || (params.volume_min.array() <= params.volume_max.array()).all())
      << "volume min above max";
  for (Camera& camera : cameras) {
    CameraData data;
    data.world_from_camera = camera.world_from_camera.RotationMatrix();
    data.camera_from_world = data.world_from_camera.transpose();
    data.center = camera.world_from_camera.translation;
    data.axis = data.camera_from_world.row(2).transpose();
    data.axis_dot_center = data.axis.dot(data.center);
    data.camera = std::move(camera);
    BuildUndistortionTable(&data);
    cameras_.push_back(std::move(data));
  }
  // Pairs whose optical axes cross most steeply first: their virtual markers
  // are the best placed, so the points they find claim their rays early.
  const int num = num_cameras();
  std::vector<std::pair<double, PairData>> ordered;
  for (int a = 0; a < num; ++a) {
    for (int b = a + 1; b < num; ++b) {
      const Eigen::Vector3d baseline = cameras_[b].center - cameras_[a].center;
      if (!(baseline.norm() > 1e-9)) continue;  // one centre: its rays meet only there
      const Eigen::Vector3d axis = baseline.normalized();
      const Eigen::Vector3d u = axis.unitOrthogonal();
      const Eigen::Vector3d v = axis.cross(u);
      PairData pair;
      pair.a = a;
      pair.b = b;
      // (axis x d) . u = d . (u x axis), and likewise for v.
      pair.plane_u = u.cross(axis);
      pair.plane_v = v.cross(axis);
      const double crossing =
          cameras_[a].world_from_camera.col(2).cross(cameras_[b].world_from_camera.col(2)).norm();
      ordered.emplace_back(crossing, pair);
    }
  }
  std::stable_sort(ordered.begin(), ordered.end(),
                   [](const auto& x, const auto& y) { return x.first > y.first; });
  for (const auto& [crossing, pair] : ordered) pairs_.push_back(pair);
}

bool TriangulationRig::MakeRay(int c, double x, double y, double radius_px, int centroid,
                               RayObservation* ray, bool clip_to_volume) const {
  UndistortedCentroid undistorted;
  return UndistortCentroid(c, x, y, &undistorted) &&
         MakeRay(c, undistorted, radius_px, centroid, ray, clip_to_volume);
}

bool TriangulationRig::UndistortCentroid(int c, double x, double y,
                                         UndistortedCentroid* undistorted) const {
  const CameraData& data = cameras_[c];
  const CameraIntrinsics& k = data.camera.intrinsics;
  const Eigen::Vector2d distorted((x - k.cx) / k.fx, (y - k.cy) / k.fy);
  Eigen::Vector2d& normalized = undistorted->normalized;
  Eigen::Matrix2d& jacobian = undistorted->jacobian;
  jacobian.setIdentity();
  undistorted->valid = false;
  if (!k.HasDistortion()) {
    if (!distorted.allFinite()) return false;
    normalized = distorted;
  } else if (!UndistortFromTable(data, distorted, &normalized, &jacobian)) {
    if (!Undistort(k, distorted, &normalized)) return false;
    Distort(k, normalized, &jacobian);
  }
  undistorted->valid = true;
  return true;
}

bool TriangulationRig::MakeRay(int c, const UndistortedCentroid& undistorted, double radius_px,
                               int centroid, RayObservation* ray, bool clip_to_volume) const {
  if (!undistorted.valid) return false;
  const CameraData& data = cameras_[c];
  const CameraIntrinsics& k = data.camera.intrinsics;
  const Eigen::Vector2d& normalized = undistorted.normalized;
  ray->normalized = normalized;
  ray->pixel_from_normalized = Eigen::Vector2d(k.fx, k.fy).asDiagonal() * undistorted.jacobian;
  // [I | -normalized] times the rotation: rows 0, 1 less normalized times row 2.
  const Eigen::Matrix<double, 2, 3> error_from_camera_rows =
      data.camera_from_world.topRows<2>() - normalized * data.camera_from_world.row(2);
  ray->error_from_world = ray->pixel_from_normalized * error_from_camera_rows;
  ray->error_offset = ray->error_from_world * data.center;
  ray->direction = data.world_from_camera * Eigen::Vector3d(normalized.x(), normalized.y(), 1.0) *
                   (1.0 / std::sqrt(1.0 + normalized.squaredNorm()));
  ray->radius_px = std::isfinite(radius_px) && radius_px > 0 ? radius_px : 0.0;
  ray->camera = c;
  ray->centroid = centroid;
  if (params_.has_volume && clip_to_volume) {
    const Eigen::Vector3d grow = Eigen::Vector3d::Constant(params_.ray_tolerance_m);
    double entry = 0, exit = 0;
    if (!ClipToBox(data.center, ray->direction, search_min_ - grow, search_max_ + grow, &entry,
                   &exit)) {
      return false;
    }
    ray->entry_m = std::max(entry, kMinDepthM);
    ray->exit_m = exit;
    if (!(ray->exit_m > ray->entry_m)) return false;
  } else {
    ray->entry_m = kMinDepthM;
    ray->exit_m = kInfinity;
  }
  return true;
}

bool RefinePoint(const TriangulationRig& rig, const RayObservation* const* rays, int count,
                 Eigen::Vector3d* point, double* residual_px, double* distance_m) {
  MC_CHECK(point != nullptr) << "RefinePoint needs a point";
  if (count < 2) return false;
  Eigen::Vector3d x = *point;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    // Normal equations of the errors e = (A x - b) / depth(x), with the
    // Jacobian (A - e axis^T) / depth (RayObservation::error_from_world).
    double h00 = 0, h01 = 0, h02 = 0, h11 = 0, h12 = 0, h22 = 0;
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    for (int k = 0; k < count; ++k) {
      const RayObservation& ray = *rays[k];
      const TriangulationRig::CameraData& camera = rig.camera(ray.camera);
      const double depth = camera.axis.dot(x) - camera.axis_dot_center;
      if (!(depth > kMinDepthM)) return false;
      const double inverse_depth = 1.0 / depth;
      const Eigen::Vector2d error = (ray.error_from_world * x - ray.error_offset) * inverse_depth;
      const Eigen::Matrix<double, 2, 3> jacobian =
          (ray.error_from_world - error * camera.axis.transpose()) * inverse_depth;
      const Eigen::Vector3d j0 = jacobian.row(0).transpose(), j1 = jacobian.row(1).transpose();
      h00 += j0.x() * j0.x() + j1.x() * j1.x();
      h01 += j0.x() * j0.y() + j1.x() * j1.y();
      h02 += j0.x() * j0.z() + j1.x() * j1.z();
      h11 += j0.y() * j0.y() + j1.y() * j1.y();
      h12 += j0.y() * j0.z() + j1.y() * j1.z();
      h22 += j0.z() * j0.z() + j1.z() * j1.z();
      gradient += error.x() * j0 + error.y() * j1;
    }
    // The symmetric 3x3 solve by its adjugate; rays (near) parallel leave the
    // matrix singular along them.
    const double c00 = h11 * h22 - h12 * h12, c01 = h02 * h12 - h01 * h22,
                 c02 = h01 * h12 - h02 * h11, c11 = h00 * h22 - h02 * h02,
                 c12 = h01 * h02 - h00 * h12, c22 = h00 * h11 - h01 * h01;
    const double det = h00 * c00 + h01 * c01 + h02 * c02;
    const double trace = h00 + h11 + h22;
    if (!(det > 1e-12 * trace * trace * trace)) return false;
    const Eigen::Vector3d step =
        -Eigen::Vector3d(c00 * gradient.x() + c01 * gradient.y() + c02 * gradient.z(),
                         c01 * gradient.x() + c11 * gradient.y() + c12 * gradient.z(),
                         c02 * gradient.x() + c12 * gradient.y() + c22 * gradient.z()) /
        det;
    if (!step.allFinite()) return false;
    x += step;
    if (step.squaredNorm() < kStepToleranceM * kStepToleranceM) break;
  }
  *point = x;
  for (int k = 0; k < count; ++k) {
    const RayObservation& ray = *rays[k];
    if (residual_px != nullptr) residual_px[k] = ReprojectionErrorPx(rig, ray, x);
    if (distance_m != nullptr) {
      distance_m[k] = (x - rig.camera(ray.camera).center).cross(ray.direction).norm();
    }
  }
  return true;
}

double ReprojectionErrorPx(const TriangulationRig& rig, const RayObservation& ray,
                           const Eigen::Vector3d& point) {
  const TriangulationRig::CameraData& camera = rig.camera(ray.camera);
  const double depth = camera.axis.dot(point) - camera.axis_dot_center;
  if (!(depth > 0)) return kInfinity;
  return (ray.error_from_world * point - ray.error_offset).norm() / depth;
}

namespace {

// One frame's work on a workspace.
class FrameTriangulation {
 public:
  FrameTriangulation(const TriangulationRig& rig, TriangulationWorkspace* ws, FramePoints* out)
      : rig_(rig),
        params_(rig.params()),
        ws_(*ws),
        out_(*out),
        volume_(params_.has_volume),
        tolerance_(params_.ray_tolerance_m),
        residual_limit_m_(params_.ResidualLimitM()) {}

  // `cached`: the frame's centroids undistorted beforehand (empty: here).
  // `record` / `replay`: the frame's virtual markers written / taken
  // (TriangulateFrame), or null.
  void Run(std::span<const std::span<const Centroid>> centroids,
           std::span<const std::span<const UndistortedCentroid>> cached,
           VirtualMarkerRecord* record, const VirtualMarkerRecord* replay) {
    cached_ = cached;
    out_.points.clear();
    out_.rays.clear();
    out_.outside.clear();
    out_.counts = FrameCounts();
    BuildRays(centroids, nullptr);
    out_.counts.rays = static_cast<int64_t>(ws_.rays.size());
    const int num_rays = static_cast<int>(ws_.rays.size());
    if (record != nullptr) {
      record->Clear();
      record->num_rays = num_rays;
      record->ray_tolerance_m = params_.ray_tolerance_m;
      record->min_cameras = params_.min_cameras;
      record->has_volume = params_.has_volume;
      record->search_min = rig_.search_min();
      record->search_max = rig_.search_max();
    }
    MC_CHECK(replay == nullptr || replay->num_rays == num_rays)
        << "a virtual-marker record of " << replay->num_rays << " rays replayed on a frame of "
        << num_rays << " rays (not a record of this frame and rig)";
    MC_CHECK(replay == nullptr ||
             (replay->ray_tolerance_m == params_.ray_tolerance_m &&
              replay->min_cameras == params_.min_cameras &&
              replay->has_volume == params_.has_volume && replay->search_min == rig_.search_min() &&
              replay->search_max == rig_.search_max()))
        << "a virtual-marker record replayed on a rig of another tolerance, min_cameras or volume";
    record_ = record;
    replay_ = replay;
    SearchCandidates();
    if (record_ != nullptr) {
      std::sort(record_->entries.begin(), record_->entries.end(),
                [](const VirtualMarkerRecord::Entry& a, const VirtualMarkerRecord::Entry& b) {
                  return std::make_pair(a.ray_a, a.ray_b) < std::make_pair(b.ray_a, b.ray_b);
                });
    }
    // The search farther out has other rays.
    record_ = nullptr;
    replay_ = nullptr;
    out_.counts.candidates = static_cast<int64_t>(ws_.candidates.size());
    Select();
    DropGhosts();
    if (params_.has_volume && params_.count_farther_out) FindPointsFartherOut(centroids);
    out_.counts.outside_volume = static_cast<int64_t>(out_.outside.size());
  }

 private:
  using Candidate = TriangulationWorkspace::Candidate;

  // Rays of the centroids (all, or those `skip` does not mark), clipped to
  // the volume while it is in force.
  void BuildRays(std::span<const std::span<const Centroid>> centroids, const uint8_t* skip) {
    MC_CHECK(static_cast<int>(centroids.size()) == rig_.num_cameras())
        << "centroids of " << centroids.size() << " cameras for a rig of " << rig_.num_cameras();
    // Room for every centroid, trimmed to the rays made at the end: MakeRay
    // sets every member, so the slots need no construction per ray (the
    // elements trimmed off are trivially destroyed and rebuilt only when the
    // next frame needs more).
    size_t num_centroids = 0;
    for (const std::span<const Centroid>& list : centroids) num_centroids += list.size();
    ws_.rays.resize(num_centroids);
    RayObservation* rays = ws_.rays.data();
    int num_rays = 0;
    ws_.camera_begin.resize(rig_.num_cameras() + 1);
    for (int c = 0, index = 0; c < rig_.num_cameras(); ++c) {
      ws_.camera_begin[c] = num_rays;
      const std::span<const Centroid> list = centroids[c];
      MC_CHECK(cached_.empty() || cached_[c].size() == list.size())
          << "camera " << c << ": " << cached_[c].size() << " undistorted centroids for "
          << list.size() << " centroids";
      for (int k = 0; k < static_cast<int>(list.size()); ++k, ++index) {
        if (skip != nullptr && skip[index]) continue;
        const bool made =
            cached_.empty()
                ? rig_.MakeRay(c, list[k].x, list[k].y, list[k].radius, k, &rays[num_rays], volume_)
                : rig_.MakeRay(c, cached_[c][k], list[k].radius, k, &rays[num_rays], volume_);
        num_rays += made;
      }
    }
    ws_.rays.resize(num_rays);
    ws_.camera_begin[rig_.num_cameras()] = num_rays;
    ws_.directions.resize(ws_.rays.size());
    for (size_t r = 0; r < ws_.rays.size(); ++r) ws_.directions[r] = ws_.rays[r].direction;
  }

  // Virtual markers of every camera pair's meeting rays into ws_.candidates.
  void SearchCandidates() {
    BuildGrids();
    const int num_rays = static_cast<int>(ws_.rays.size());
    ws_.seeded.assign(num_rays, 0);
    ws_.candidate_of.assign(num_rays, -1);
    if (ws_.wide.size() < ws_.rays.size()) ws_.wide.resize(ws_.rays.size());
    ws_.wide_count = 0;
    ws_.candidates.clear();
    ws_.candidate_rays.clear();
    ws_.candidate_residuals.clear();
    ws_.near_rays.clear();
    if (params_.pair_search == PairSearch::kEpipolar) {
      for (const TriangulationRig::PairData& pair : rig_.pairs()) SearchPairEpipolar(pair);
    } else {
      for (const TriangulationRig::PairData& pair : rig_.pairs()) SearchPairBruteForce(pair);
    }
  }

  // The points farther outside the volume than the search reaches, so that a
  // subject who left it is never lost silently: the centroids no accepted
  // point took are triangulated again with nothing bounding the search, and
  // the points of kOutsideMinRays rays or more outside the volume are
  // counted (out_.outside). The points written are unchanged.
  void FindPointsFartherOut(std::span<const std::span<const Centroid>> centroids) {
    const int num_cameras = rig_.num_cameras();
    ws_.centroid_begin.resize(num_cameras + 1);
    ws_.centroid_begin[0] = 0;
    for (int c = 0; c < num_cameras; ++c) {
      ws_.centroid_begin[c + 1] = ws_.centroid_begin[c] + static_cast<int>(centroids[c].size());
    }
    const int num_centroids = ws_.centroid_begin[num_cameras];
    ws_.taken.assign(num_centroids, 0);
    int taken = 0;
    for (int index : ws_.accepted) {
      const Candidate& c = ws_.candidates[index];
      for (int k = 0; k < c.ray_count; ++k) {
        const RayObservation& ray = ws_.rays[ws_.candidate_rays[c.ray_begin + k]];
        ws_.taken[ws_.centroid_begin[ray.camera] + ray.centroid] = 1;
        ++taken;
      }
    }
    const int min_rays = std::max(kOutsideMinRays, params_.min_cameras);
    if (num_centroids - taken < min_rays) return;
    volume_ = false;
    BuildRays(centroids, ws_.taken.data());
    int cameras_with_rays = 0;
    for (int c = 0; c < num_cameras; ++c) {
      cameras_with_rays += ws_.camera_begin[c + 1] > ws_.camera_begin[c];
    }
    if (cameras_with_rays >= min_rays) {
      SearchCandidates();
      Select();
      for (int index : ws_.accepted) {
        const Candidate& c = ws_.candidates[index];
        if (c.ray_count < min_rays) continue;
        if (InBox(c.position, params_.volume_min, params_.volume_max)) continue;
        out_.outside.push_back(c.position);
      }
    }
    volume_ = true;
  }

  // A grid per camera with about two cells per ray, over its rays' bounds.
  void BuildGrids() {
    const int num_cameras = rig_.num_cameras();
    ws_.grids.resize(num_cameras);
    ws_.cells.clear();
    ws_.cell_rays.resize(ws_.rays.size());
    for (int c = 0; c < num_cameras; ++c) {
      TriangulationWorkspace::Grid& grid = ws_.grids[c];
      const int begin = ws_.camera_begin[c], end = ws_.camera_begin[c + 1];
      grid.cell_begin = static_cast<int>(ws_.cells.size());
      if (begin == end) {
        grid.nx = grid.ny = 0;
        continue;
      }
      double x0 = kInfinity, y0 = kInfinity, x1 = -kInfinity, y1 = -kInfinity;
      grid.max_radius_px = 0;
      for (int r = begin; r < end; ++r) {
        grid.max_radius_px = std::max(grid.max_radius_px, ws_.rays[r].radius_px);
        const Eigen::Vector2d& n = ws_.rays[r].normalized;
        x0 = std::min(x0, n.x());
        x1 = std::max(x1, n.x());
        y0 = std::min(y0, n.y());
        y1 = std::max(y1, n.y());
      }
      const int side = std::max(1, static_cast<int>(std::ceil(std::sqrt(2.0 * (end - begin)))));
      grid.x0 = x0;
      grid.y0 = y0;
      grid.x1 = x1;
      grid.y1 = y1;
      grid.nx = grid.ny = side;
      // A ray through normalized n' passes at least depth |n - n'| /
      // sqrt(1 + |n'|^2) from a point at depth that projects to n (the first
      // two components of (n, 1) x (n', 1)); this bounds the denominator
      // over the camera's rays.
      const double far_x = std::max(std::abs(x0), std::abs(x1));
      const double far_y = std::max(std::abs(y0), std::abs(y1));
      grid.stretch = std::sqrt(1.0 + far_x * far_x + far_y * far_y) * (1 + 1e-9);
      grid.inverse_cell_x = side / std::max(x1 - x0, 1e-9);
      grid.inverse_cell_y = side / std::max(y1 - y0, 1e-9);
      const int num_cells = side * side;
      ws_.cells.resize(grid.cell_begin + num_cells + 1, 0);
      int* offsets = &ws_.cells[grid.cell_begin];
      std::fill(offsets, offsets + num_cells + 1, 0);
      for (int r = begin; r < end; ++r) ++offsets[CellOf(grid, ws_.rays[r].normalized) + 1];
      for (int i = 0; i < num_cells; ++i) offsets[i + 1] += offsets[i];
      ws_.cell_fill.assign(offsets, offsets + num_cells);
      for (int r = begin; r < end; ++r) {
        ws_.cell_rays[begin + ws_.cell_fill[CellOf(grid, ws_.rays[r].normalized)]++] = r;
      }
    }
  }

  static int Clamp(double value, int n) {
    if (!(value >= 0)) return 0;
    if (value >= n) return n - 1;
    return static_cast<int>(value);
  }
  static int CellOf(const TriangulationWorkspace::Grid& grid, const Eigen::Vector2d& n) {
    return Clamp((n.y() - grid.y0) * grid.inverse_cell_y, grid.ny) * grid.nx +
           Clamp((n.x() - grid.x0) * grid.inverse_cell_x, grid.nx);
  }

  // Calls visit(ray) for the rays of camera c whose normalized points may lie
  // within `radius` (normalized units) of (nx, ny): those of the grid cells
  // the square around it touches.
  template <typename Visit>
  void ForEachRayNear(int c, double nx, double ny, double radius, const Visit& visit) const {
    const TriangulationWorkspace::Grid& grid = ws_.grids[c];
    if (grid.nx == 0) return;
    if (nx + radius < grid.x0 || nx - radius > grid.x1 || ny + radius < grid.y0 ||
        ny - radius > grid.y1) {
      return;
    }
    const int ix0 = Clamp((nx - radius - grid.x0) * grid.inverse_cell_x, grid.nx);
    const int ix1 = Clamp((nx + radius - grid.x0) * grid.inverse_cell_x, grid.nx);
    const int iy0 = Clamp((ny - radius - grid.y0) * grid.inverse_cell_y, grid.ny);
    const int iy1 = Clamp((ny + radius - grid.y0) * grid.inverse_cell_y, grid.ny);
    const int* offsets = &ws_.cells[grid.cell_begin];
    const int* rays = &ws_.cell_rays[ws_.camera_begin[c]];
    for (int iy = iy0; iy <= iy1; ++iy) {
      for (int ix = ix0; ix <= ix1; ++ix) {
        const int cell = iy * grid.nx + ix;
        for (int k = offsets[cell]; k < offsets[cell + 1]; ++k) visit(rays[k]);
      }
    }
  }

  // Refines on the rays in `set`; fills ws_.residual_px / residual_m.
  bool Refine(const std::vector<int>& set, Eigen::Vector3d* x) {
    ws_.ray_pointers.resize(set.size());
    for (size_t k = 0; k < set.size(); ++k) ws_.ray_pointers[k] = &ws_.rays[set[k]];
    ws_.residual_px.resize(set.size());
    ws_.residual_m.resize(set.size());
    return RefinePoint(rig_, ws_.ray_pointers.data(), static_cast<int>(set.size()), x,
                       ws_.residual_px.data(), ws_.residual_m.data());
  }

  // The ray of `set` (an index into it) that breaks a residual limit by the
  // largest factor, or -1; the residuals are those of the last Refine(set).
  int WorstRay(const std::vector<int>& set) const {
    int worst = -1;
    double worst_ratio = 1.0;
    for (size_t k = 0; k < set.size(); ++k) {
      const int camera = ws_.rays[set[k]].camera;
      const double ratio = std::max(ws_.residual_px[k] / params_.ResidualLimitPx(camera),
                                    ws_.residual_m[k] / residual_limit_m_);
      if (ratio > worst_ratio) {
        worst_ratio = ratio;
        worst = static_cast<int>(k);
      }
    }
    return worst;
  }

  // Refines on `set`, dropping the worst ray (into ws_.dropped) while some
  // ray breaks a residual limit. False when fewer than min_cameras rays are
  // left or the point is not determined.
  bool RefineRobustly(std::vector<int>* set, Eigen::Vector3d* x) {
    while (true) {
      if (static_cast<int>(set->size()) < params_.min_cameras) return false;
      if (!Refine(*set, x)) return false;
      const int worst = WorstRay(*set);
      if (worst < 0) return true;
      ws_.dropped.push_back((*set)[worst]);
      set->erase(set->begin() + worst);
    }
  }

  void Summarize(const std::vector<int>& set, Candidate* candidate) const {
    double sum_px = 0, sum_m = 0;
    for (size_t k = 0; k < set.size(); ++k) {
      sum_px += ws_.residual_px[k] * ws_.residual_px[k];
      sum_m += ws_.residual_m[k] * ws_.residual_m[k];
    }
    candidate->residual_px = std::sqrt(sum_px / set.size());
    candidate->ray_distance_m = std::sqrt(sum_m / set.size());
  }

  // The rays within twice the tolerance of `x` into ws_.wide, camera by
  // camera.
  void GatherWide(const Eigen::Vector3d& x) {
    // Sized to the frame's rays in SearchCandidates: a ray enters at most once.
    TriangulationWorkspace::WideRay* wide = ws_.wide.data();
    int count = 0;
    const double reach = 2 * tolerance_;
    const double reach2 = reach * reach;
    for (int c = 0; c < rig_.num_cameras(); ++c) {
      if (ws_.grids[c].nx == 0) continue;
      const TriangulationRig::CameraData& camera = rig_.camera(c);
      const Eigen::Vector3d offset = x - camera.center;
      const Eigen::Vector3d p = camera.camera_from_world * offset;
      if (!(p.z() > kMinDepthM)) continue;
      const double iz = 1.0 / p.z();
      const double nx = p.x() * iz, ny = p.y() * iz;
      // Rays farther than `radius` in normalized units are farther than
      // `reach` from x (Grid::stretch).
      const double radius = reach * ws_.grids[c].stretch * iz;
      ForEachRayNear(c, nx, ny, radius, [&](int r) {
        const double distance2 = offset.cross(ws_.directions[r]).squaredNorm();
        if (distance2 <= reach2) wide[count++] = {r, c, distance2};
      });
    }
    ws_.wide_count = count;
  }

  // Of ws_.wide, per camera the ray nearest to `x` within the tolerance into
  // ws_.gathered, the others within it into ws_.near (when `near` is set).
  // `at_centre`: x is the point of the last GatherWide, whose distances are
  // then taken as they are (the same expression, so the same bits).
  void PickFromWide(const Eigen::Vector3d& x, bool near, bool at_centre = false) {
    ws_.gathered.clear();
    if (near) ws_.near.clear();
    const double tolerance2 = tolerance_ * tolerance_;
    int camera = -1, best = -1;
    double best_distance2 = kInfinity;
    const int count = ws_.wide_count;
    for (int k = 0; k <= count; ++k) {
      const int r = k < count ? ws_.wide[k].ray : -1;
      const int c = r >= 0 ? ws_.wide[k].camera : -1;
      if (c != camera) {
        if (best >= 0) ws_.gathered.push_back(best);
        camera = c;
        best = -1;
        best_distance2 = kInfinity;
      }
      if (r < 0) break;
      if (std::find(ws_.dropped.begin(), ws_.dropped.end(), r) != ws_.dropped.end()) continue;
      const double distance2 =
          at_centre ? ws_.wide[k].distance2
                    : (x - rig_.camera(c).center).cross(ws_.directions[r]).squaredNorm();
      if (!(distance2 <= tolerance2)) continue;
      if (distance2 < best_distance2) {
        if (near && best >= 0) ws_.near.push_back(best);
        best = r;
        best_distance2 = distance2;
      } else if (near) {
        ws_.near.push_back(r);
      }
    }
  }

  // A virtual marker at the meeting point of two rays: gathers the rays
  // passing near it, refines, takes the rays passing near the refined point,
  // drops outliers, and keeps the result as a candidate.
  // The pair (ray_a, ray_b) placed it (the key of its VirtualMarkerRecord).
  void EvaluateVirtualMarker(const Eigen::Vector3d& virtual_marker, int ray_a, int ray_b) {
    Eigen::Vector3d centre = virtual_marker;  // of ws_.wide
    Eigen::Vector3d x = virtual_marker;
    ws_.dropped.clear();
    // The first gather and refinement: no limit enters them yet.
    if (!FirstRound(virtual_marker, ray_a, ray_b, &x)) return;
    // Refine, drop the worst ray when it breaks a limit, take the rays
    // nearest to the new point (never a dropped one), until the set holds.
    bool settled = false;
    for (int round = 0; round < kMaxRounds && !settled; ++round) {
      if (round > 0) {
        if (static_cast<int>(ws_.gathered.size()) < params_.min_cameras) return;
        if (!Refine(ws_.gathered, &x)) return;
      }
      const int worst = WorstRay(ws_.gathered);
      if (worst >= 0) ws_.dropped.push_back(ws_.gathered[worst]);
      // Rays within the tolerance of x are within twice of the centre as
      // long as x stays within the tolerance of it.
      if ((x - centre).squaredNorm() > tolerance_ * tolerance_) {
        centre = x;
        GatherWide(centre);
      }
      ws_.kept.assign(ws_.gathered.begin(), ws_.gathered.end());
      PickFromWide(x, true);
      settled = worst < 0 && ws_.gathered == ws_.kept;
    }
    if (!settled) return;
    if (volume_ && !InBox(x, rig_.search_min(), rig_.search_max())) return;
    Candidate candidate;
    candidate.position = x;
    Summarize(ws_.gathered, &candidate);
    candidate.ray_begin = static_cast<int>(ws_.candidate_rays.size());
    candidate.ray_count = static_cast<int>(ws_.gathered.size());
    ws_.candidate_rays.insert(ws_.candidate_rays.end(), ws_.gathered.begin(), ws_.gathered.end());
    for (size_t k = 0; k < ws_.gathered.size(); ++k) {
      ws_.candidate_residuals.push_back(static_cast<float>(ws_.residual_px[k]));
    }
    candidate.near_begin = static_cast<int>(ws_.near_rays.size());
    ws_.near_rays.insert(ws_.near_rays.end(), ws_.near.begin(), ws_.near.end());
    ws_.near_rays.insert(ws_.near_rays.end(), ws_.dropped.begin(), ws_.dropped.end());
    candidate.near_count = static_cast<int>(ws_.near_rays.size()) - candidate.near_begin;
    const int index = static_cast<int>(ws_.candidates.size());
    ws_.candidates.push_back(candidate);
    const bool trusted = candidate.ray_count >= kSeedingSupport;
    for (int r : ws_.gathered) {
      if (ws_.candidate_of[r] < 0) ws_.candidate_of[r] = index;
      if (trusted) ws_.seeded[r] = 1;
    }
  }

  // EvaluateVirtualMarker's first round: the rays near the virtual marker
  // (ws_.wide, ws_.gathered) and the point refined on them (*x, with
  // ws_.residual_px / residual_m), from replay_ when it holds the pair, else
  // computed (and written to record_). False when too few rays gathered or
  // the refinement failed.
  bool FirstRound(const Eigen::Vector3d& virtual_marker, int ray_a, int ray_b, Eigen::Vector3d* x) {
    if (replay_ != nullptr) {
      const auto& entries = replay_->entries;
      const auto it =
          std::lower_bound(entries.begin(), entries.end(), std::make_pair(ray_a, ray_b),
                           [](const VirtualMarkerRecord::Entry& e, const std::pair<int, int>& key) {
                             return std::make_pair(e.ray_a, e.ray_b) < key;
                           });
      if (it != entries.end() && it->ray_a == ray_a && it->ray_b == ray_b) {
        if (!it->refined) return false;
        std::copy_n(replay_->wide.begin() + it->wide_begin, it->wide_count, ws_.wide.begin());
        ws_.wide_count = it->wide_count;
        const auto set = replay_->rays.begin() + it->set_begin;
        ws_.gathered.assign(set, set + it->set_count);
        const auto px = replay_->residual_px.begin() + it->set_begin;
        ws_.residual_px.assign(px, px + it->set_count);
        const auto m = replay_->residual_m.begin() + it->set_begin;
        ws_.residual_m.assign(m, m + it->set_count);
        *x = it->position;
        return true;
      }
    }
    GatherWide(virtual_marker);
    PickFromWide(virtual_marker, false, true);
    const bool refined =
        static_cast<int>(ws_.gathered.size()) >= params_.min_cameras && Refine(ws_.gathered, x);
    if (record_ != nullptr) {
      VirtualMarkerRecord::Entry entry;
      entry.ray_a = ray_a;
      entry.ray_b = ray_b;
      entry.refined = refined;
      if (refined) {
        entry.wide_begin = static_cast<int>(record_->wide.size());
        entry.wide_count = ws_.wide_count;
        record_->wide.insert(record_->wide.end(), ws_.wide.begin(),
                             ws_.wide.begin() + ws_.wide_count);
        entry.set_begin = static_cast<int>(record_->rays.size());
        entry.set_count = static_cast<int>(ws_.gathered.size());
        record_->rays.insert(record_->rays.end(), ws_.gathered.begin(), ws_.gathered.end());
        record_->residual_px.insert(record_->residual_px.end(), ws_.residual_px.begin(),
                                    ws_.residual_px.end());
        record_->residual_m.insert(record_->residual_m.end(), ws_.residual_m.begin(),
                                   ws_.residual_m.end());
        entry.position = *x;
      }
      record_->entries.push_back(entry);
    }
    return refined;
  }

  // The exact test of rays i (camera a) and j (camera b): their lines pass
  // within the tolerance, steeply enough, with the closest points inside the
  // (grown) volume in front of both cameras.
  void TestPair(int i, int j, const Eigen::Vector3d& center_a, const Eigen::Vector3d& center_b) {
    // Both rays already in one candidate: that virtual marker was placed.
    if (ws_.candidate_of[i] >= 0 && ws_.candidate_of[i] == ws_.candidate_of[j]) return;
    ++out_.counts.pair_tests;
    const RayObservation& ri = ws_.rays[i];
    const RayObservation& rj = ws_.rays[j];
    const Eigen::Vector3d offset = center_a - center_b;
    const double b = ri.direction.dot(rj.direction);
    const double denominator = 1.0 - b * b;  // sin^2 of the angle between them
    if (!(denominator > min_sin2_)) return;
    const double d = ri.direction.dot(offset), e = rj.direction.dot(offset);
    const double s = (b * e - d) / denominator;
    const double t = (e - b * d) / denominator;
    if (s < ri.entry_m || s > ri.exit_m || t < rj.entry_m || t > rj.exit_m) return;
    const Eigen::Vector3d pa = center_a + s * ri.direction;
    const Eigen::Vector3d pb = center_b + t * rj.direction;
    if (!((pa - pb).squaredNorm() <= tolerance_ * tolerance_)) return;
    EvaluateVirtualMarker(0.5 * (pa + pb), i, j);
  }

  void SearchPairEpipolar(const TriangulationRig::PairData& pair) {
    const int a_begin = ws_.camera_begin[pair.a], a_end = ws_.camera_begin[pair.a + 1];
    const int b_begin = ws_.camera_begin[pair.b], b_end = ws_.camera_begin[pair.b + 1];
    if (a_begin == a_end || b_begin == b_end) return;
    ws_.sorted.clear();
    for (int j = b_begin; j < b_end; ++j) {
      if (ws_.seeded[j]) continue;
      const Eigen::Vector3d& d = ws_.rays[j].direction;
      const double x = d.dot(pair.plane_u), y = d.dot(pair.plane_v);
      if (!(x * x + y * y > 1e-18)) continue;  // along the baseline
      ws_.sorted.emplace_back(PseudoAngle(x, y), j);
    }
    if (ws_.sorted.empty()) return;
    std::sort(ws_.sorted.begin(), ws_.sorted.end());
    const Eigen::Vector3d& center_a = rig_.camera(pair.a).center;
    const Eigen::Vector3d& center_b = rig_.camera(pair.b).center;
    const auto scan = [&](int i, float lo, float hi) {
      auto it = std::lower_bound(ws_.sorted.begin(), ws_.sorted.end(),
                                 std::make_pair(lo, std::numeric_limits<int>::min()));
      for (; it != ws_.sorted.end() && it->first <= hi; ++it) {
        if (ws_.seeded[it->second]) continue;
        TestPair(i, it->second, center_a, center_b);
        if (ws_.seeded[i]) return true;
      }
      return false;
    };
    for (int i = a_begin; i < a_end; ++i) {
      if (ws_.seeded[i]) continue;
      const RayObservation& ray = ws_.rays[i];
      const double x = ray.direction.dot(pair.plane_u), y = ray.direction.dot(pair.plane_v);
      const double sin_alpha2 = x * x + y * y;
      if (!(sin_alpha2 > 1e-18)) continue;
      // A point of this ray s along it lies s sin(alpha) from the baseline; a
      // ray of b within the tolerance of it has an epipolar plane at most
      // asin(tolerance / (s sin(alpha))) away.
      const double ratio = tolerance_ / (ray.entry_m * std::sqrt(sin_alpha2));
      const double window = ratio >= 1 ? 4.0 : std::asin(ratio) * 1.0001 + 1e-6;
      if (window >= 2.0) {
        scan(i, 0.0f, 4.0f);
        continue;
      }
      const float q = PseudoAngle(x, y);
      const float lo = static_cast<float>(q - window), hi = static_cast<float>(q + window);
      if (scan(i, std::max(lo, 0.0f), hi)) continue;
      if (lo < 0 && scan(i, lo + 4.0f, 4.0f)) continue;
      if (hi >= 4.0f) scan(i, 0.0f, hi - 4.0f);
    }
  }

  void SearchPairBruteForce(const TriangulationRig::PairData& pair) {
    const int a_begin = ws_.camera_begin[pair.a], a_end = ws_.camera_begin[pair.a + 1];
    const int b_begin = ws_.camera_begin[pair.b], b_end = ws_.camera_begin[pair.b + 1];
    const Eigen::Vector3d& center_a = rig_.camera(pair.a).center;
    const Eigen::Vector3d& center_b = rig_.camera(pair.b).center;
    for (int i = a_begin; i < a_end; ++i) {
      for (int j = b_begin; j < b_end; ++j) TestPair(i, j, center_a, center_b);
    }
  }

  // Most rays first, then the smallest residual, then the earliest.
  bool Better(int x, int y) const {
    const Candidate& a = ws_.candidates[x];
    const Candidate& b = ws_.candidates[y];
    if (a.ray_count != b.ray_count) return a.ray_count > b.ray_count;
    if (a.residual_px != b.residual_px) return a.residual_px < b.residual_px;
    return x < y;
  }

  // Greedy by quality: a candidate takes its rays unless a better one took
  // some first; then it is refitted on the rest and queued again.
  void Select() {
    const int num_rays = static_cast<int>(ws_.rays.size());
    ws_.claimed_by.assign(num_rays, -1);
    ws_.accepted.clear();
    ws_.heap.resize(ws_.candidates.size());
    for (size_t k = 0; k < ws_.candidates.size(); ++k) ws_.heap[k] = static_cast<int>(k);
    const auto worse = [this](int x, int y) { return Better(y, x); };
    std::make_heap(ws_.heap.begin(), ws_.heap.end(), worse);
    while (!ws_.heap.empty()) {
      std::pop_heap(ws_.heap.begin(), ws_.heap.end(), worse);
      const int index = ws_.heap.back();
      ws_.heap.pop_back();
      Candidate& candidate = ws_.candidates[index];
      ws_.gathered.clear();
      for (int k = 0; k < candidate.ray_count; ++k) {
        const int r = ws_.candidate_rays[candidate.ray_begin + k];
        if (ws_.claimed_by[r] < 0) ws_.gathered.push_back(r);
      }
      if (static_cast<int>(ws_.gathered.size()) < candidate.ray_count) {
        // Some rays are taken: refit on the others and queue it again.
        Eigen::Vector3d x = candidate.position;
        ws_.dropped.clear();
        if (!RefineRobustly(&ws_.gathered, &x)) continue;
        if (volume_ && !InBox(x, rig_.search_min(), rig_.search_max())) continue;
        candidate.position = x;
        Summarize(ws_.gathered, &candidate);
        candidate.ray_count = static_cast<int>(ws_.gathered.size());
        std::copy(ws_.gathered.begin(), ws_.gathered.end(),
                  ws_.candidate_rays.begin() + candidate.ray_begin);
        for (size_t k = 0; k < ws_.gathered.size(); ++k) {
          ws_.candidate_residuals[candidate.ray_begin + k] = static_cast<float>(ws_.residual_px[k]);
        }
        ws_.heap.push_back(index);
        std::push_heap(ws_.heap.begin(), ws_.heap.end(), worse);
        continue;
      }
      const int point = static_cast<int>(ws_.accepted.size());
      for (int r : ws_.gathered) ws_.claimed_by[r] = point;
      ws_.accepted.push_back(index);
    }
  }

  // Drops accepted points all of whose rays another point with more rays
  // explains (duplicate or merged blobs, leftover rays meeting by chance),
  // then writes the rest out. A point explains a ray that passes within the
  // tolerance of it (a ray it could have taken, but took a closer one of
  // that camera), and, in a camera where it took no ray, a blob that overlaps
  // its image there (its own blob, merged with another or displaced): the
  // image's radius is the point's marker radius, estimated from the radii of
  // its blobs and their depths.
  void DropGhosts() {
    ws_.explained_by.assign(ws_.rays.size(), 0);
    int fewest_rays = std::numeric_limits<int>::max();
    for (int index : ws_.accepted) {
      fewest_rays = std::min(fewest_rays, ws_.candidates[index].ray_count);
    }
    if (fewest_rays > kGhostTestMaxRays) fewest_rays = std::numeric_limits<int>::max();
    for (int index : ws_.accepted) {
      const Candidate& q = ws_.candidates[index];
      if (q.ray_count <= fewest_rays) continue;  // explains nothing a weaker point holds
      for (int k = 0; k < q.near_count; ++k) {
        int& explained = ws_.explained_by[ws_.near_rays[q.near_begin + k]];
        explained = std::max(explained, q.ray_count);
      }
      MarkOverlappingBlobs(q);
    }
    for (int index : ws_.accepted) {
      const Candidate& c = ws_.candidates[index];
      bool ghost = c.ray_count <= kGhostTestMaxRays;
      for (int k = 0; k < c.ray_count && ghost; ++k) {
        ghost = ws_.explained_by[ws_.candidate_rays[c.ray_begin + k]] > c.ray_count;
      }
      if (ghost) {
        ++out_.counts.ghosts_dropped;
        continue;
      }
      // Searched beyond the volume: dropped there, counted when it is more
      // than two rays meeting by chance.
      if (params_.has_volume && !InBox(c.position, params_.volume_min, params_.volume_max)) {
        if (c.ray_count >= std::max(kOutsideMinRays, params_.min_cameras)) {
          out_.outside.push_back(c.position);
        }
        continue;
      }
      TriangulatedPoint point;
      point.position = c.position;
      point.residual_px = c.residual_px;
      point.ray_distance_m = c.ray_distance_m;
      point.ray_begin = static_cast<int>(out_.rays.size());
      point.ray_count = c.ray_count;
      for (int k = 0; k < c.ray_count; ++k) {
        const RayObservation& ray = ws_.rays[ws_.candidate_rays[c.ray_begin + k]];
        out_.rays.push_back({ray.camera, ray.centroid, ws_.candidate_residuals[c.ray_begin + k]});
      }
      out_.points.push_back(point);
    }
    out_.counts.points = static_cast<int64_t>(out_.points.size());
  }

  // Marks the blobs that overlap the image of point q in the cameras where q
  // has no ray as explained by it.
  void MarkOverlappingBlobs(const Candidate& q) {
    // The marker's radius (m): median of blob radius times depth over focal
    // length of its rays.
    ws_.marker_radius.clear();
    uint32_t cameras_with_ray = 0;
    for (int k = 0; k < q.ray_count; ++k) {
      const RayObservation& ray = ws_.rays[ws_.candidate_rays[q.ray_begin + k]];
      cameras_with_ray |= 1u << (ray.camera & 31);
      if (ray.radius_px <= 0) continue;
      const TriangulationRig::CameraData& camera = rig_.camera(ray.camera);
      const double depth = (camera.camera_from_world * (q.position - camera.center)).z();
      ws_.marker_radius.push_back(ray.radius_px * depth / camera.camera.intrinsics.fx);
    }
    if (ws_.marker_radius.empty()) return;
    const double marker_radius_m = MedianInPlace(std::span<double>(ws_.marker_radius));
    for (int c = 0; c < rig_.num_cameras(); ++c) {
      if (ws_.grids[c].nx == 0) continue;
      if (c < 32 && (cameras_with_ray & (1u << c))) continue;
      if (c >= 32 && HasRayOfCamera(q, c)) continue;
      const TriangulationRig::CameraData& camera = rig_.camera(c);
      const Eigen::Vector3d p = camera.camera_from_world * (q.position - camera.center);
      if (!(p.z() > kMinDepthM)) continue;
      const double iz = 1.0 / p.z();
      const Eigen::Vector2d n(p.x() * iz, p.y() * iz);
      const double image_radius_px = camera.camera.intrinsics.fx * marker_radius_m * iz;
      // Normalized units per pixel, with room for the distortion's stretch.
      const double per_px =
          1.5 / std::min(camera.camera.intrinsics.fx, camera.camera.intrinsics.fy);
      const double radius = (image_radius_px + ws_.grids[c].max_radius_px) * per_px;
      ForEachRayNear(c, n.x(), n.y(), radius, [&](int r) {
        const RayObservation& ray = ws_.rays[r];
        const double distance_px = (ray.pixel_from_normalized * (n - ray.normalized)).norm();
        if (distance_px <= ray.radius_px + image_radius_px) {
          ws_.explained_by[r] = std::max(ws_.explained_by[r], q.ray_count);
        }
      });
    }
  }

  bool HasRayOfCamera(const Candidate& q, int c) const {
    for (int k = 0; k < q.ray_count; ++k) {
      if (ws_.rays[ws_.candidate_rays[q.ray_begin + k]].camera == c) return true;
    }
    return false;
  }

  const TriangulationRig& rig_;
  const TriangulationParams& params_;
  TriangulationWorkspace& ws_;
  FramePoints& out_;
  bool volume_;  // the volume bounds the search (off while looking outside it)
  std::span<const std::span<const UndistortedCentroid>>
      cached_;                                   // the frame's, when undistorted beforehand
  VirtualMarkerRecord* record_ = nullptr;        // the search's virtual markers go here
  const VirtualMarkerRecord* replay_ = nullptr;  // or come from here
  const double tolerance_;
  const double residual_limit_m_;
  const double min_sin2_ = std::pow(std::sin(params_.min_ray_angle_rad), 2);
};

}  // namespace

void TriangulateFrame(const TriangulationRig& rig,
                      std::span<const std::span<const Centroid>> centroids,
                      TriangulationWorkspace* workspace, FramePoints* out) {
  TriangulateFrame(rig, centroids, {}, workspace, out);
}

void TriangulateFrame(const TriangulationRig& rig,
                      std::span<const std::span<const Centroid>> centroids,
                      std::span<const std::span<const UndistortedCentroid>> undistorted,
                      TriangulationWorkspace* workspace, FramePoints* out) {
  TriangulateFrame(rig, centroids, undistorted, workspace, out, nullptr, nullptr);
}

void TriangulateFrame(const TriangulationRig& rig,
                      std::span<const std::span<const Centroid>> centroids,
                      std::span<const std::span<const UndistortedCentroid>> undistorted,
                      TriangulationWorkspace* workspace, FramePoints* out,
                      VirtualMarkerRecord* record, const VirtualMarkerRecord* replay) {
  MC_CHECK(workspace != nullptr && out != nullptr) << "TriangulateFrame needs a workspace";
  MC_CHECK(undistorted.empty() || undistorted.size() == centroids.size())
      << "undistorted centroids of " << undistorted.size() << " cameras for centroids of "
      << centroids.size() << " cameras";
  MC_CHECK(record == nullptr || record != replay) << "a record cannot replay itself";
  FrameTriangulation(rig, workspace, out).Run(centroids, undistorted, record, replay);
}

}  // namespace mc
