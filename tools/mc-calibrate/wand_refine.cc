#include "tools/mc-calibrate/wand_refine.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <array>
#include <cmath>

#include "core/util/error.h"

namespace mc {
namespace {

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.inverse() * b).angle() * 180.0 / M_PI;
}

struct Difference {
  double shift_mm, rotation_deg;
};

Difference Compare(const Rigid3d& previous_from_new, const Camera& refined,
                   const Camera& previous) {
  const Rigid3d moved = previous_from_new * refined.world_from_camera;
  return {1000.0 * (moved.translation - previous.world_from_camera.translation).norm(),
          AngleDeg(moved.rotation, previous.world_from_camera.rotation)};
}

// Least squares over the given cameras: the rotation is the chordal mean of
// their per-camera rotations, the translation matches the centres' means.
Rigid3d FitTransform(const std::vector<Camera>& refined, const std::vector<Camera>& previous,
                     const std::vector<uint8_t>& use) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_new = Eigen::Vector3d::Zero(), mean_previous = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t c = 0; c < refined.size(); ++c) {
    if (!use[c]) continue;
    sum +=
        (previous[c].world_from_camera.rotation * refined[c].world_from_camera.rotation.inverse())
            .toRotationMatrix();
    mean_new += refined[c].world_from_camera.translation;
    mean_previous += previous[c].world_from_camera.translation;
    ++n;
  }
  MC_CHECK(n > 0);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
  if (rotation.determinant() < 0) {
    Eigen::Matrix3d u = svd.matrixU();
    u.col(2) *= -1;
    rotation = u * svd.matrixV().transpose();
  }
  mean_new /= n;
  mean_previous /= n;
  return Rigid3d(rotation, mean_previous - rotation * mean_new);
}

}  // namespace

void CameraMoveOptions::Validate() const {
  if (!(moved_mm > 0)) throw UsageError("--moved-mm must be > 0");
  if (!(moved_deg > 0)) throw UsageError("--moved-deg must be > 0");
}

std::vector<Camera> PreviousCameras(const Calibration& previous, const std::string& previous_path,
                                    const std::vector<std::string>& ids,
                                    const std::vector<std::array<int, 2>>& sizes) {
  std::vector<Camera> cameras;
  for (size_t c = 0; c < ids.size(); ++c) {
    const int index = previous.FindCamera(ids[c]);
    if (index < 0) {
      throw InputError(previous_path, "", "has no camera '" + ids[c] + "' (the wand trial has it)",
                       "refine a calibration of the same cameras, or calibrate from scratch "
                       "(leave out --refine)");
    }
    const Camera& camera = previous.cameras[index];
    if (camera.width != sizes[c][0] || camera.height != sizes[c][1]) {
      throw InputError(previous_path, "camera '" + ids[c] + "'",
                       "image size " + std::to_string(camera.width) + "x" +
                           std::to_string(camera.height) + " differs from the wand trial's " +
                           std::to_string(sizes[c][0]) + "x" + std::to_string(sizes[c][1]),
                       "refine the calibration of the cameras that recorded the trial");
    }
    cameras.push_back(camera);
  }
  return cameras;
}

Rigid3d AlignToPreviousCameras(const std::vector<Camera>& refined,
                               const std::vector<Camera>& previous,
                               const CameraMoveOptions& options, CameraMoves* moves) {
  MC_CHECK(refined.size() == previous.size() && !refined.empty());
  const int C = static_cast<int>(refined.size());
  // Consensus: the camera whose own transform most others agree with, with
  // tolerances three times the thresholds (one camera's transform carries its
  // orientation error over the studio's size).
  std::vector<uint8_t> agree(C, 0), best_agree(C, 0);
  int best_count = -1;
  double best_spread = 0;
  for (int c = 0; c < C; ++c) {
    const Rigid3d candidate =
        previous[c].world_from_camera * refined[c].world_from_camera.Inverse();
    int count = 0;
    double spread = 0;
    for (int j = 0; j < C; ++j) {
      const Difference d = Compare(candidate, refined[j], previous[j]);
      agree[j] = d.shift_mm < 3 * options.moved_mm && d.rotation_deg < 3 * options.moved_deg;
      if (agree[j]) {
        ++count;
        spread += d.shift_mm / options.moved_mm + d.rotation_deg / options.moved_deg;
      }
    }
    if (count > best_count || (count == best_count && spread < best_spread)) {
      best_count = count;
      best_spread = spread;
      best_agree = agree;
    }
  }
  // Least squares on the agreeing cameras, then once more on those within the
  // thresholds.
  Rigid3d previous_from_new = FitTransform(refined, previous, best_agree);
  std::vector<uint8_t> unmoved(C, 0);
  int count = 0;
  for (int c = 0; c < C; ++c) {
    const Difference d = Compare(previous_from_new, refined[c], previous[c]);
    unmoved[c] = d.shift_mm <= options.moved_mm && d.rotation_deg <= options.moved_deg;
    count += unmoved[c];
  }
  if (count > 0) previous_from_new = FitTransform(refined, previous, unmoved);

  CameraMoves local;
  local.moved_mm = options.moved_mm;
  local.moved_deg = options.moved_deg;
  local.unmoved = 0;
  for (int c = 0; c < C; ++c) {
    const Difference d = Compare(previous_from_new, refined[c], previous[c]);
    CameraMove move;
    move.id = refined[c].id;
    move.shift_mm = d.shift_mm;
    move.rotation_deg = d.rotation_deg;
    move.moved = d.shift_mm > options.moved_mm || d.rotation_deg > options.moved_deg;
    local.unmoved += !move.moved;
    local.cameras.push_back(move);
  }
  if (moves) *moves = std::move(local);
  return previous_from_new;
}

}  // namespace mc
