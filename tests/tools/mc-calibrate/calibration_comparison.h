#pragma once

// What the camera-calibration accuracy tests share: the initial guess they
// start from and how a recovered calibration is compared with the truth.

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "formats/calibration/calibration_file.h"

namespace mc::test {

// The truth with intrinsics 2 % off (focal x 1.02, the principal point moved
// by ~10 px, no distortion) and no extrinsics: where a wand calibration starts.
inline Calibration PerturbedIntrinsics(const Calibration& truth) {
  Calibration initial = truth;
  for (size_t c = 0; c < initial.cameras.size(); ++c) {
    CameraIntrinsics& k = initial.cameras[c].intrinsics;
    k.fx *= 1.02;
    k.fy *= 1.02;
    k.cx += (c % 2 ? 10 : -10);
    k.cy += (c % 3 ? 8 : -8);
    k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0;
    initial.cameras[c].world_from_camera = Rigid3d();
  }
  return initial;
}

// scale * rotation * x + translation: recovered world -> true world.
struct Similarity {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

// Without a floor trial the world frame is a convention (the gauge): the
// rotation that best maps the recovered camera orientations onto the true
// ones (chordal mean), then scale and translation by least squares on the
// centres.
inline Similarity AlignGauge(const Calibration& recovered, const Calibration& truth) {
  const size_t C = truth.cameras.size();
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (size_t c = 0; c < C; ++c) {
    sum += truth.cameras[c].world_from_camera.RotationMatrix() *
           recovered.cameras[c].world_from_camera.RotationMatrix().transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() > 0 ? 1 : -1;
  Similarity s;
  s.rotation = svd.matrixU() * d * svd.matrixV().transpose();
  Eigen::Vector3d mean_from = Eigen::Vector3d::Zero(), mean_to = Eigen::Vector3d::Zero();
  for (size_t c = 0; c < C; ++c) {
    mean_from += s.rotation * recovered.cameras[c].CenterInWorld();
    mean_to += truth.cameras[c].CenterInWorld();
  }
  mean_from /= static_cast<double>(C);
  mean_to /= static_cast<double>(C);
  double numerator = 0, denominator = 0;
  for (size_t c = 0; c < C; ++c) {
    const Eigen::Vector3d a = s.rotation * recovered.cameras[c].CenterInWorld() - mean_from;
    numerator += a.dot(truth.cameras[c].CenterInWorld() - mean_to);
    denominator += a.squaredNorm();
  }
  s.scale = numerator / denominator;
  s.translation = mean_to - s.scale * mean_from;
  return s;
}

// The recovered cameras moved by `s` into the true world.
inline Calibration Aligned(const Calibration& recovered, const Similarity& s) {
  Calibration aligned = recovered;
  for (Camera& camera : aligned.cameras) {
    camera.world_from_camera = Rigid3d(
        Eigen::Quaterniond(s.rotation * camera.world_from_camera.RotationMatrix()).normalized(),
        s.scale * s.rotation * camera.world_from_camera.translation + s.translation);
  }
  return aligned;
}

inline double CentreErrorMm(const Camera& a, const Camera& b) {
  return 1000 * (a.CenterInWorld() - b.CenterInWorld()).norm();
}

inline double AngleDeg(const Camera& a, const Camera& b) {
  return a.world_from_camera.rotation.angularDistance(b.world_from_camera.rotation) * 180 / M_PI;
}

// The worst camera of an aligned calibration against the truth.
struct CameraErrors {
  double centre_mm = 0;
  double angle_deg = 0;
  double focal = 0;  // relative: |f / f_true - 1|
  double principal_point_px = 0;
};

inline CameraErrors WorstCameraErrors(const Calibration& aligned, const Calibration& truth) {
  CameraErrors e;
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    const Camera& t = truth.cameras[c];
    const Camera& a = aligned.cameras[c];
    e.centre_mm = std::max(e.centre_mm, CentreErrorMm(a, t));
    e.angle_deg = std::max(e.angle_deg, AngleDeg(a, t));
    e.focal = std::max({e.focal, std::abs(a.intrinsics.fx / t.intrinsics.fx - 1),
                        std::abs(a.intrinsics.fy / t.intrinsics.fy - 1)});
    e.principal_point_px =
        std::max({e.principal_point_px, std::abs(a.intrinsics.cx - t.intrinsics.cx),
                  std::abs(a.intrinsics.cy - t.intrinsics.cy)});
  }
  return e;
}

}  // namespace mc::test
