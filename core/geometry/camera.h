#pragma once

#include <Eigen/Core>
#include <string>

#include "core/geometry/rigid3.h"

namespace mc {

// Pinhole intrinsics plus OpenCV's distortion model (k1 k2 p1 p2 k3), so that
// calibrations move between this project and OpenCV unchanged.
//
// Pixel convention (OpenCV's): the centre of the top-left pixel is (0, 0), x to
// the right, y down; the camera looks along +z, x right, y down.
struct CameraIntrinsics {
  double fx = 0, fy = 0;  // focal lengths in pixels
  double cx = 0, cy = 0;  // principal point in pixels
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  // The nine parameters in the order above: fx fy cx cy k1 k2 p1 p2 k3.
  static constexpr int kNumParams = 9;
  Eigen::Matrix<double, kNumParams, 1> ToVector() const;
  static CameraIntrinsics FromVector(const Eigen::Matrix<double, kNumParams, 1>& v);
  bool HasDistortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
};

struct Camera {
  std::string id;      // the name stage files use for this camera
  std::string serial;  // device serial (may be empty)
  int width = 0;       // image size in pixels
  int height = 0;
  CameraIntrinsics intrinsics;
  Rigid3d world_from_camera;

  Rigid3d camera_from_world() const { return world_from_camera.Inverse(); }
  Eigen::Vector3d CenterInWorld() const { return world_from_camera.translation; }
  // Whether a pixel lies on the sensor (pixel centres 0..width-1, edges -0.5).
  bool InImage(const Eigen::Vector2d& pixel) const;
};

// A half-line in the world: origin + s * direction, s >= 0, |direction| = 1.
struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
};

// Applies the distortion to normalized image coordinates (x/z, y/z).
// `jacobian` (optional): d distorted / d normalized.
Eigen::Vector2d Distort(const CameraIntrinsics& intrinsics, const Eigen::Vector2d& normalized,
                        Eigen::Matrix2d* jacobian = nullptr);

// Whether normalized coordinates lie inside the distortion's fold: the radial
// map rho -> rho * (1 + k1 rho^2 + k2 rho^4 + k3 rho^6) still increases up to
// their radius, so Distort is one-to-one there. Beyond the fold a point far
// outside the field of view would land back inside the image as a ghost.
bool InDistortionDomain(const CameraIntrinsics& intrinsics, const Eigen::Vector2d& normalized);

// Inverts Distort by Newton's method from the distorted point (residual below
// ~1e-12). Returns false when it does not converge or converges beyond the fold
// (a point far outside the calibrated field, where the polynomial folds over).
bool Undistort(const CameraIntrinsics& intrinsics, const Eigen::Vector2d& distorted,
               Eigen::Vector2d* normalized);

// Projects a point in the camera frame to pixels. Returns false for a point
// at or behind the camera (z <= 1e-9 m) or outside InDistortionDomain; the
// outputs are then unset.
// Jacobians (optional): d pixel / d point_in_camera and d pixel / d intrinsics
// (parameter order of CameraIntrinsics::ToVector).
bool ProjectCameraPoint(
    const CameraIntrinsics& intrinsics, const Eigen::Vector3d& point_in_camera,
    Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, 3>* jacobian_point = nullptr,
    Eigen::Matrix<double, 2, CameraIntrinsics::kNumParams>* jacobian_intrinsics = nullptr);

// Projects a world point; `jacobian_point` is d pixel / d point_in_world.
bool ProjectToPixel(const Camera& camera, const Eigen::Vector3d& point_in_world,
                    Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, 3>* jacobian_point = nullptr);

// The ray in the world through a (distorted) pixel: undistorts the point, never
// the image. Returns false when undistortion fails.
bool PixelToRay(const Camera& camera, const Eigen::Vector2d& pixel, Ray* ray_in_world);

// The closest points of two rays' lines: s, t with origin + s * direction.
// Returns false for (near-)parallel rays.
bool ClosestPointsOfRays(const Ray& a, const Ray& b, double* s, double* t);

// Distance from a point to a ray's line.
double DistanceToRay(const Ray& ray, const Eigen::Vector3d& point);

// The point with the least sum of squared perpendicular distances to the lines
// of `count` rays (linear least squares; where a ray's half-line points is not
// considered). Returns false for count < 2 or (near-)parallel rays, where the
// point is not determined; `point` is then unset. Allocates nothing.
bool IntersectRays(const Ray* rays, int count, Eigen::Vector3d* point);

}  // namespace mc
