#include "tools/mc-calibrate/capture_volume.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "core/util/error.h"

namespace mc {
namespace {

std::string Point(const Eigen::Vector3d& x) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << "(" << x.x() << ", " << x.y() << ", " << x.z()
      << ")";
  return out.str();
}

}  // namespace

std::string CaptureVolume::Describe() const {
  if (!found) return "no place is seen by enough cameras: no capture_volume written";
  return "capture_volume " + Point(min) + " to " + Point(max) +
         " m: where the cameras see together; the wand's path spans " + Point(wand_min) + " to " +
         Point(wand_max) + " m";
}

CaptureVolume CaptureVolumeFromCameras(const std::vector<Camera>& cameras,
                                       const std::vector<Eigen::Vector3d>& wand_markers_in_world,
                                       const CaptureVolumeOptions& options) {
  MC_CHECK(options.min_views >= 1 && options.cell_m > 0 && options.reach > 0)
      << "CaptureVolumeOptions";
  CaptureVolume volume;
  if (static_cast<int>(cameras.size()) < options.min_views || wand_markers_in_world.empty()) {
    return volume;
  }
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  volume.wand_min = Eigen::Vector3d::Constant(kInfinity);
  volume.wand_max = Eigen::Vector3d::Constant(-kInfinity);
  double farthest = 0;
  for (const Eigen::Vector3d& x : wand_markers_in_world) {
    volume.wand_min = volume.wand_min.cwiseMin(x);
    volume.wand_max = volume.wand_max.cwiseMax(x);
    for (const Camera& camera : cameras) {
      farthest = std::max(farthest, (x - camera.CenterInWorld()).norm());
    }
  }
  const double max_depth = options.reach * farthest;
  // Sample the box of the cameras and the wand, grown by the part of the
  // reach that can lie beyond them.
  Eigen::Vector3d lo = volume.wand_min, hi = volume.wand_max;
  for (const Camera& camera : cameras) {
    lo = lo.cwiseMin(camera.CenterInWorld());
    hi = hi.cwiseMax(camera.CenterInWorld());
  }
  const double grow = std::max(0.0, max_depth - (hi - lo).norm()) + options.cell_m;
  lo -= Eigen::Vector3d::Constant(grow);
  hi += Eigen::Vector3d::Constant(grow);
  if (options.floor_known) lo.z() = std::max(lo.z(), 0.0);
  Eigen::Vector3i cells;
  for (int k = 0; k < 3; ++k) {
    cells[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo[k]) / options.cell_m)));
  }
  std::vector<Rigid3d> camera_from_world;
  for (const Camera& camera : cameras) camera_from_world.push_back(camera.camera_from_world());
  const auto index = [&](int i, int j, int k) {
    return (static_cast<int64_t>(i) * cells.y() + j) * cells.z() + k;
  };
  std::vector<uint8_t> seen(static_cast<size_t>(cells.x()) * cells.y() * cells.z(), 0);
  for (int i = 0; i < cells.x(); ++i) {
    for (int j = 0; j < cells.y(); ++j) {
      for (int k = 0; k < cells.z(); ++k) {
        const Eigen::Vector3d x = lo + options.cell_m * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        int views = 0;
        for (size_t c = 0; c < cameras.size() && views < options.min_views; ++c) {
          const Eigen::Vector3d in_camera = camera_from_world[c] * x;
          if (in_camera.z() < options.min_depth_m || in_camera.norm() > max_depth) continue;
          Eigen::Vector2d pixel;
          if (!ProjectCameraPoint(cameras[c].intrinsics, in_camera, &pixel)) continue;
          views += cameras[c].InImage(pixel);
        }
        seen[index(i, j, k)] = views >= options.min_views;
        volume.samples_seen += views >= options.min_views;
      }
    }
  }
  if (volume.samples_seen == 0) return volume;
  // From the wand's path, each face moves out one cell at a time while the
  // slab beyond it is (nearly) all seen: the box around the wave that the
  // cameras still cover together.
  Eigen::Vector3i first, last;  // cell indices, inclusive
  for (int k = 0; k < 3; ++k) {
    first[k] = std::clamp(static_cast<int>((volume.wand_min[k] - lo[k]) / options.cell_m), 0,
                          cells[k] - 1);
    last[k] = std::clamp(static_cast<int>((volume.wand_max[k] - lo[k]) / options.cell_m), 0,
                         cells[k] - 1);
  }
  const auto slab_seen = [&](int axis, int at) {
    int64_t total = 0, covered = 0;
    Eigen::Vector3i from = first, to = last;
    from[axis] = to[axis] = at;
    for (int i = from.x(); i <= to.x(); ++i) {
      for (int j = from.y(); j <= to.y(); ++j) {
        for (int k = from.z(); k <= to.z(); ++k) {
          ++total;
          covered += seen[index(i, j, k)];
        }
      }
    }
    return covered >= options.slab_coverage * total;
  };
  for (bool grew = true; grew;) {
    grew = false;
    for (int axis = 0; axis < 3; ++axis) {
      if (first[axis] > 0 && slab_seen(axis, first[axis] - 1)) {
        --first[axis];
        grew = true;
      }
      if (last[axis] + 1 < cells[axis] && slab_seen(axis, last[axis] + 1)) {
        ++last[axis];
        grew = true;
      }
    }
  }
  volume.found = true;
  volume.min = lo + options.cell_m * first.cast<double>();
  volume.max = lo + options.cell_m * (last.cast<double>() + Eigen::Vector3d::Ones());
  if (options.floor_known) volume.min.z() = std::max(volume.min.z(), 0.0);
  return volume;
}

}  // namespace mc
