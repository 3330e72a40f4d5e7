#include "tools/mc-synth/placement.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/util/error.h"

namespace mc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct PathExtent {
  Eigen::Vector3d mean_root = Eigen::Vector3d::Zero();
  Eigen::Vector3d min = Eigen::Vector3d::Constant(kInfinity);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-kInfinity);
  std::vector<Eigen::Vector3d> frame_min, frame_max;  // per frame, over its markers
};

PathExtent MeasurePath(const Model& model, const Eigen::MatrixXd& motion) {
  PathExtent path;
  KinematicsData data(model);
  const int frames = static_cast<int>(motion.rows());
  path.frame_min.resize(frames, Eigen::Vector3d::Constant(kInfinity));
  path.frame_max.resize(frames, Eigen::Vector3d::Constant(-kInfinity));
  for (int f = 0; f < frames; ++f) {
    ForwardKinematics(model, motion.row(f).transpose(), &data);
    path.mean_root += data.link_origin_in_world[0] / static_cast<double>(frames);
    for (const Eigen::Vector3d& x : data.marker_in_world) {
      path.frame_min[f] = path.frame_min[f].cwiseMin(x);
      path.frame_max[f] = path.frame_max[f].cwiseMax(x);
    }
    path.min = path.min.cwiseMin(path.frame_min[f]);
    path.max = path.max.cwiseMax(path.frame_max[f]);
  }
  return path;
}

// Where the path, shifted by `shift`, leaves the volume.
PlacementSummary Check(const PathExtent& path, const Eigen::Vector3d& shift,
                       const Eigen::Vector3d& volume_min, const Eigen::Vector3d& volume_max) {
  PlacementSummary summary;
  summary.shift = shift;
  summary.frames = static_cast<int>(path.frame_min.size());
  summary.path_min = path.min + shift;
  summary.path_max = path.max + shift;
  summary.beyond_min = (volume_min - summary.path_min).cwiseMax(0.0);
  summary.beyond_max = (summary.path_max - volume_max).cwiseMax(0.0);
  for (int f = 0; f < summary.frames; ++f) {
    if (!(path.frame_min[f].allFinite())) continue;  // a frame without markers
    const bool inside = ((path.frame_min[f] + shift).array() >= volume_min.array()).all() &&
                        ((path.frame_max[f] + shift).array() <= volume_max.array()).all();
    if (inside) continue;
    if (summary.first_outside < 0) summary.first_outside = f;
    ++summary.frames_outside;
  }
  return summary;
}

}  // namespace

bool ParsePlacement(const std::string& text, Placement* placement) {
  if (text == "fit")
    *placement = Placement::kFit;
  else if (text == "centre" || text == "center")
    *placement = Placement::kCentre;
  else if (text == "mean")
    *placement = Placement::kMean;
  else if (text == "none")
    *placement = Placement::kNone;
  else
    return false;
  return true;
}

const char* ToString(Placement placement) {
  switch (placement) {
    case Placement::kFit:
      return "fit";
    case Placement::kCentre:
      return "centre";
    case Placement::kMean:
      return "mean";
    case Placement::kNone:
      return "none";
  }
  return "?";
}

std::string PlacementSummary::Report() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "placed by '" << ToString(used) << "', shifted ("
      << shift.x() << ", " << shift.y() << ", " << shift.z() << ") m; ";
  if (Fits()) {
    out << "the whole path fits the volume";
    return out.str();
  }
  out << frames_outside << " of " << frames << " frames leave the volume (first: row "
      << first_outside << "), by";
  const char* axes = "xyz";
  for (int k = 0; k < 3; ++k) {
    if (beyond_min[k] > 0) out << " " << beyond_min[k] << " m below " << axes[k] << " min";
    if (beyond_max[k] > 0) out << " " << beyond_max[k] << " m above " << axes[k] << " max";
  }
  return out.str();
}

PlacementSummary PlaceInVolume(const Model& model, const Eigen::Vector3d& volume_min,
                               const Eigen::Vector3d& volume_max, double marker_radius,
                               Placement placement, Eigen::MatrixXd* motion) {
  MC_CHECK(motion != nullptr && model.num_links() > 0) << "PlaceInVolume needs a motion";
  const PathExtent path = MeasurePath(model, *motion);
  const Eigen::Vector2d centre = 0.5 * (volume_min + volume_max).head<2>();
  Eigen::Vector3d on_floor = Eigen::Vector3d::Zero();
  if (std::isfinite(path.min.z())) on_floor.z() = volume_min.z() + marker_radius - path.min.z();
  const auto shift_for = [&](Placement p) {
    Eigen::Vector3d shift = on_floor;
    if (p == Placement::kMean) {
      shift.head<2>() = centre - path.mean_root.head<2>();
    } else if (p == Placement::kCentre && path.min.allFinite()) {
      shift.head<2>() = centre - 0.5 * (path.min + path.max).head<2>();
    }
    return shift;
  };
  PlacementSummary summary;
  if (placement == Placement::kFit) {
    summary = Check(path, shift_for(Placement::kMean), volume_min, volume_max);
    summary.used = Placement::kMean;
    if (!summary.FitsHorizontally()) {
      summary = Check(path, shift_for(Placement::kCentre), volume_min, volume_max);
      summary.used = Placement::kCentre;
    }
  } else {
    summary = Check(path, shift_for(placement), volume_min, volume_max);
    summary.used = placement;
  }
  const Eigen::Vector3d in_joint =
      model.link(0).parent_from_joint.RotationMatrix().transpose() * summary.shift;
  for (int k = 0; k < 3; ++k) motion->col(k).array() += in_joint[k];
  return summary;
}

PlacementSummary CheckInVolume(const Model& model, const Eigen::MatrixXd& motion,
                               const Eigen::Vector3d& volume_min,
                               const Eigen::Vector3d& volume_max) {
  PlacementSummary summary =
      Check(MeasurePath(model, motion), Eigen::Vector3d::Zero(), volume_min, volume_max);
  summary.used = Placement::kNone;
  return summary;
}

}  // namespace mc
