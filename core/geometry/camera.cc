#include "core/geometry/camera.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "core/util/error.h"

namespace mc {
namespace {

constexpr double kMinDepth = 1e-9;  // metres in front of the camera centre

// Undistort stops once the residual (normalized units, relative to the point's
// size) is below kTightTolerance and accepts anything below kTolerance when
// rounding stops further progress. 1e-12 is ~1e-9 px at f = 1000 px.
constexpr double kTightTolerance = 1e-14;
constexpr double kTolerance = 1e-12;
constexpr int kMaxIterations = 50;
constexpr int kMaxHalvings = 20;

// sin^2 of the angle below which two rays count as parallel (~1e-6 rad).
constexpr double kParallelSin2 = 1e-12;

// d/drho of rho * (1 + k1 rho^2 + k2 rho^4 + k3 rho^6) as a function of u = rho^2.
double RadialSlope(const CameraIntrinsics& k, double u) {
  return 1.0 + u * (3.0 * k.k1 + u * (5.0 * k.k2 + u * 7.0 * k.k3));
}

Eigen::Matrix2d Inverse2(const Eigen::Matrix2d& m, double det) {
  Eigen::Matrix2d inverse;
  inverse << m(1, 1), -m(0, 1), -m(1, 0), m(0, 0);
  return inverse / det;
}

}  // namespace

Eigen::Matrix<double, CameraIntrinsics::kNumParams, 1> CameraIntrinsics::ToVector() const {
  Eigen::Matrix<double, kNumParams, 1> v;
  v << fx, fy, cx, cy, k1, k2, p1, p2, k3;
  return v;
}

CameraIntrinsics CameraIntrinsics::FromVector(const Eigen::Matrix<double, kNumParams, 1>& v) {
  CameraIntrinsics out;
  out.fx = v[0];
  out.fy = v[1];
  out.cx = v[2];
  out.cy = v[3];
  out.k1 = v[4];
  out.k2 = v[5];
  out.p1 = v[6];
  out.p2 = v[7];
  out.k3 = v[8];
  return out;
}

bool Camera::InImage(const Eigen::Vector2d& pixel) const {
  // Written so that NaN is outside.
  return pixel.x() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() < height - 0.5;
}

Eigen::Vector2d Distort(const CameraIntrinsics& k, const Eigen::Vector2d& normalized,
                        Eigen::Matrix2d* jacobian) {
  const double x = normalized.x();
  const double y = normalized.y();
  const double xx = x * x;
  const double yy = y * y;
  const double xy = x * y;
  const double r2 = xx + yy;
  const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  // As cv::projectPoints: tangential terms 2 p1 x y + p2 (r2 + 2 x^2) and
  // p1 (r2 + 2 y^2) + 2 p2 x y.
  Eigen::Vector2d distorted(x * radial + 2.0 * k.p1 * xy + k.p2 * (r2 + 2.0 * xx),
                            y * radial + k.p1 * (r2 + 2.0 * yy) + 2.0 * k.p2 * xy);
  if (jacobian != nullptr) {
    // d radial / d r2.
    const double slope = k.k1 + r2 * (2.0 * k.k2 + r2 * 3.0 * k.k3);
    (*jacobian)(0, 0) = radial + 2.0 * xx * slope + 2.0 * k.p1 * y + 6.0 * k.p2 * x;
    (*jacobian)(0, 1) = 2.0 * xy * slope + 2.0 * k.p1 * x + 2.0 * k.p2 * y;
    (*jacobian)(1, 0) = 2.0 * xy * slope + 2.0 * k.p1 * x + 2.0 * k.p2 * y;
    (*jacobian)(1, 1) = radial + 2.0 * yy * slope + 6.0 * k.p1 * y + 2.0 * k.p2 * x;
  }
  return distorted;
}

bool InDistortionDomain(const CameraIntrinsics& k, const Eigen::Vector2d& normalized) {
  const double u_max = normalized.squaredNorm();
  if (!std::isfinite(u_max)) return false;
  if (!(RadialSlope(k, u_max) > 0)) return false;
  // The slope is a cubic in u with value 1 at u = 0: it can dip to zero only at
  // an interior minimum, a root of its derivative 3 k1 + 10 k2 u + 21 k3 u^2.
  const double a = 21.0 * k.k3;
  const double b = 10.0 * k.k2;
  const double c = 3.0 * k.k1;
  double roots[2];
  int num_roots = 0;
  if (a == 0) {
    if (b != 0) roots[num_roots++] = -c / b;
  } else {
    const double discriminant = b * b - 4.0 * a * c;
    if (discriminant >= 0) {
      // The stable form of the quadratic formula.
      const double q = -0.5 * (b + std::copysign(std::sqrt(discriminant), b));
      if (q != 0) roots[num_roots++] = c / q;
      roots[num_roots++] = q / a;
    }
  }
  for (int i = 0; i < num_roots; ++i) {
    if (roots[i] > 0 && roots[i] < u_max && !(RadialSlope(k, roots[i]) > 0)) return false;
  }
  return true;
}

bool Undistort(const CameraIntrinsics& k, const Eigen::Vector2d& distorted,
               Eigen::Vector2d* normalized) {
  MC_CHECK(normalized != nullptr) << "Undistort needs an output";
  if (!distorted.allFinite()) return false;
  if (!k.HasDistortion()) {
    *normalized = distorted;
    return true;
  }
  const double scale = 1.0 + distorted.norm();
  Eigen::Vector2d x = distorted;  // a good start: distortion is a perturbation
  Eigen::Matrix2d jacobian;
  Eigen::Vector2d residual = Distort(k, x, &jacobian) - distorted;
  double error = residual.norm();
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    if (error <= kTightTolerance * scale) break;
    const double det = jacobian.determinant();
    // At or past a fold the map has no local inverse.
    if (!(det > 0)) return false;
    Eigen::Vector2d step = Inverse2(jacobian, det) * residual;
    if (!step.allFinite()) return false;
    // Halve steps that do not reduce the residual: near the fold a full Newton
    // step can jump past it.
    bool reduced = false;
    for (int halving = 0; halving < kMaxHalvings && !reduced; ++halving, step *= 0.5) {
      const Eigen::Vector2d candidate = x - step;
      Eigen::Matrix2d candidate_jacobian;
      const Eigen::Vector2d candidate_residual =
          Distort(k, candidate, &candidate_jacobian) - distorted;
      const double candidate_error = candidate_residual.norm();
      if (candidate_error < error) {
        x = candidate;
        jacobian = candidate_jacobian;
        residual = candidate_residual;
        error = candidate_error;
        reduced = true;
      }
    }
    if (!reduced) break;  // rounding stalls it: accepted below if close enough
  }
  if (!(error <= kTolerance * scale)) return false;
  // A root past the fold is the wrong one of several preimages.
  if (!(jacobian.determinant() > 0) || !InDistortionDomain(k, x)) return false;
  *normalized = x;
  return true;
}

bool ProjectCameraPoint(
    const CameraIntrinsics& k, const Eigen::Vector3d& point_in_camera, Eigen::Vector2d* pixel,
    Eigen::Matrix<double, 2, 3>* jacobian_point,
    Eigen::Matrix<double, 2, CameraIntrinsics::kNumParams>* jacobian_intrinsics) {
  MC_CHECK(pixel != nullptr) << "ProjectCameraPoint needs an output";
  const double z = point_in_camera.z();
  if (!(z > kMinDepth)) return false;
  const double inverse_z = 1.0 / z;
  const Eigen::Vector2d normalized(point_in_camera.x() * inverse_z,
                                   point_in_camera.y() * inverse_z);
  if (!InDistortionDomain(k, normalized)) return false;
  Eigen::Matrix2d distort_jacobian;
  const Eigen::Vector2d distorted =
      Distort(k, normalized, jacobian_point != nullptr ? &distort_jacobian : nullptr);
  *pixel = Eigen::Vector2d(k.fx * distorted.x() + k.cx, k.fy * distorted.y() + k.cy);

  if (jacobian_point != nullptr) {
    // d normalized / d point.
    Eigen::Matrix<double, 2, 3> normalized_jacobian;
    normalized_jacobian << inverse_z, 0, -normalized.x() * inverse_z, 0, inverse_z,
        -normalized.y() * inverse_z;
    Eigen::Matrix2d focal = Eigen::Vector2d(k.fx, k.fy).asDiagonal();
    *jacobian_point = focal * distort_jacobian * normalized_jacobian;
  }
  if (jacobian_intrinsics != nullptr) {
    const double x = normalized.x();
    const double y = normalized.y();
    const double r2 = x * x + y * y;
    const double r4 = r2 * r2;
    const double r6 = r4 * r2;
    auto& j = *jacobian_intrinsics;
    // Columns: fx fy cx cy k1 k2 p1 p2 k3.
    j.setZero();
    j(0, 0) = distorted.x();
    j(1, 1) = distorted.y();
    j(0, 2) = 1.0;
    j(1, 3) = 1.0;
    j(0, 4) = k.fx * x * r2;
    j(1, 4) = k.fy * y * r2;
    j(0, 5) = k.fx * x * r4;
    j(1, 5) = k.fy * y * r4;
    j(0, 6) = k.fx * 2.0 * x * y;
    j(1, 6) = k.fy * (r2 + 2.0 * y * y);
    j(0, 7) = k.fx * (r2 + 2.0 * x * x);
    j(1, 7) = k.fy * 2.0 * x * y;
    j(0, 8) = k.fx * x * r6;
    j(1, 8) = k.fy * y * r6;
  }
  return true;
}

bool ProjectToPixel(const Camera& camera, const Eigen::Vector3d& point_in_world,
                    Eigen::Vector2d* pixel, Eigen::Matrix<double, 2, 3>* jacobian_point) {
  const Eigen::Matrix3d world_from_camera_rotation = camera.world_from_camera.RotationMatrix();
  const Eigen::Vector3d point_in_camera = world_from_camera_rotation.transpose() *
                                          (point_in_world - camera.world_from_camera.translation);
  Eigen::Matrix<double, 2, 3> jacobian_camera_point;
  if (!ProjectCameraPoint(camera.intrinsics, point_in_camera, pixel,
                          jacobian_point != nullptr ? &jacobian_camera_point : nullptr)) {
    return false;
  }
  if (jacobian_point != nullptr) {
    *jacobian_point = jacobian_camera_point * world_from_camera_rotation.transpose();
  }
  return true;
}

bool PixelToRay(const Camera& camera, const Eigen::Vector2d& pixel, Ray* ray_in_world) {
  MC_CHECK(ray_in_world != nullptr) << "PixelToRay needs an output";
  const CameraIntrinsics& k = camera.intrinsics;
  const Eigen::Vector2d distorted((pixel.x() - k.cx) / k.fx, (pixel.y() - k.cy) / k.fy);
  Eigen::Vector2d normalized;
  if (!Undistort(k, distorted, &normalized)) return false;
  const Eigen::Vector3d direction_in_camera =
      Eigen::Vector3d(normalized.x(), normalized.y(), 1.0).normalized();
  ray_in_world->origin = camera.world_from_camera.translation;
  ray_in_world->direction = camera.world_from_camera.rotation * direction_in_camera;
  return true;
}

bool ClosestPointsOfRays(const Ray& a, const Ray& b, double* s, double* t) {
  MC_CHECK(s != nullptr && t != nullptr) << "ClosestPointsOfRays needs outputs";
  // Minimise |a.origin + s a.direction - b.origin - t b.direction|^2.
  const Eigen::Vector3d offset = a.origin - b.origin;
  const double aa = a.direction.squaredNorm();
  const double ab = a.direction.dot(b.direction);
  const double bb = b.direction.squaredNorm();
  const double a_offset = a.direction.dot(offset);
  const double b_offset = b.direction.dot(offset);
  // aa bb - ab^2 = |a|^2 |b|^2 sin^2(angle).
  const double denominator = aa * bb - ab * ab;
  if (!(denominator > kParallelSin2 * aa * bb)) return false;
  *s = (ab * b_offset - bb * a_offset) / denominator;
  *t = (aa * b_offset - ab * a_offset) / denominator;
  return true;
}

double DistanceToRay(const Ray& ray, const Eigen::Vector3d& point) {
  return (point - ray.origin).cross(ray.direction).norm() / ray.direction.norm();
}

bool IntersectRays(const Ray* rays, int count, Eigen::Vector3d* point) {
  MC_CHECK(point != nullptr) << "IntersectRays needs an output";
  MC_CHECK(count <= 0 || rays != nullptr) << "IntersectRays got " << count << " rays at null";
  if (count < 2) return false;
  // Normal equations of sum_i |(I - d_i d_i^T)(p - o_i)|^2, with the projector
  // onto the plane normal to each (normalised) direction.
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d d = rays[i].direction.normalized();
    const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - d * d.transpose();
    normal += projector;
    rhs += projector * rays[i].origin;
  }
  // Eigenvalues lie in [0, count]; the smallest is ~angle^2/2 per pair of rays,
  // zero when all are parallel. Fixed-size: no allocation.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(normal);
  if (eigen.info() != Eigen::Success) return false;
  const Eigen::Vector3d& values = eigen.eigenvalues();  // ascending
  if (!(values[0] > 0.5 * kParallelSin2 * values[2])) return false;
  const Eigen::Matrix3d& vectors = eigen.eigenvectors();
  *point = vectors * (vectors.transpose() * rhs).cwiseQuotient(values);
  return true;
}

}  // namespace mc
