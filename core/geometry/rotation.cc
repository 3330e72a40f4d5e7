#include "core/geometry/rotation.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;

constexpr int kAxes[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
constexpr const char* kNames[6] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};

Eigen::Vector3d Nearest(const Eigen::Vector3d& angles, const Eigen::Vector3d& previous) {
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    out[i] = angles[i] + 2 * kPi * std::round((previous[i] - angles[i]) / (2 * kPi));
  }
  return out;
}

// Both branches of a Tait-Bryan decomposition: (a, b, c) and
// (a + pi, pi - b, c + pi) give the same matrix.
void Branches(const Eigen::Matrix3d& rotation, EulerOrder order, Eigen::Vector3d* first,
              Eigen::Vector3d* second) {
  const int* axes = kAxes[static_cast<int>(order)];
  *first = rotation.eulerAngles(axes[0], axes[1], axes[2]);
  *second = Eigen::Vector3d((*first)[0] + kPi, kPi - (*first)[1], (*first)[2] + kPi);
}

}  // namespace

Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
}

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d k = Skew(w);
  double a, b;  // R = I + a K + b K^2
  if (theta2 < 1e-10) {
    a = 1.0 - theta2 / 6.0;
    b = 0.5 - theta2 / 24.0;
  } else {
    const double theta = std::sqrt(theta2);
    const double half_sin = std::sin(0.5 * theta);
    a = std::sin(theta) / theta;
    // 1 - cos = 2 sin^2(theta/2): no cancellation at small angles.
    b = 2.0 * half_sin * half_sin / theta2;
  }
  return Eigen::Matrix3d::Identity() + a * k + b * k * k;
}

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& rotation) {
  // Through the quaternion: accurate near 0 and near pi alike.
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // theta ~ 2 s
  const double theta = 2.0 * std::atan2(s, q.w());
  return v * (theta / s);
}

Eigen::Matrix3d RightJacobianSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d k = Skew(w);
  double a, b;  // Jr = I - a K + b K^2
  if (theta2 < 1e-10) {
    a = 0.5 - theta2 / 24.0;
    b = 1.0 / 6.0 - theta2 / 120.0;
  } else {
    const double theta = std::sqrt(theta2);
    const double half_sin = std::sin(0.5 * theta);
    // 1 - cos = 2 sin^2(theta/2): the plain form loses ~1e-12 near 1e-5 rad.
    a = 2.0 * half_sin * half_sin / theta2;
    b = (theta - std::sin(theta)) / (theta2 * theta);
  }
  return Eigen::Matrix3d::Identity() - a * k + b * k * k;
}

Eigen::Matrix3d RightJacobianInverseSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d k = Skew(w);
  double b;  // Jr^-1 = I + K/2 + b K^2
  if (theta2 < 1e-10) {
    b = 1.0 / 12.0 + theta2 / 720.0;
  } else {
    const double theta = std::sqrt(theta2);
    b = 1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  }
  return Eigen::Matrix3d::Identity() + 0.5 * k + b * k * k;
}

bool ParseEulerOrder(const std::string& text, EulerOrder* order) {
  std::string upper = text;
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return std::toupper(c); });
  for (int i = 0; i < 6; ++i) {
    if (upper == kNames[i]) {
      *order = static_cast<EulerOrder>(i);
      return true;
    }
  }
  return false;
}

std::string ToString(EulerOrder order) { return kNames[static_cast<int>(order)]; }

int EulerAxis(EulerOrder order, int i) { return kAxes[static_cast<int>(order)][i]; }

Eigen::Matrix3d EulerToMatrix(const Eigen::Vector3d& angles, EulerOrder order) {
  const int* axes = kAxes[static_cast<int>(order)];
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i) {
    r = r * Eigen::AngleAxisd(angles[i], Eigen::Vector3d::Unit(axes[i])).toRotationMatrix();
  }
  return r;
}

double WrapAngle(double angle) {
  double wrapped = std::remainder(angle, 2 * kPi);
  return wrapped <= -kPi ? wrapped + 2 * kPi : wrapped;
}

Eigen::Vector3d MatrixToEuler(const Eigen::Matrix3d& rotation, EulerOrder order) {
  Eigen::Vector3d first, second;
  Branches(rotation, order, &first, &second);
  Eigen::Vector3d chosen = std::abs(WrapAngle(first[1])) <= kPi / 2 ? first : second;
  return Eigen::Vector3d(WrapAngle(chosen[0]), WrapAngle(chosen[1]), WrapAngle(chosen[2]));
}

Eigen::Vector3d MatrixToEulerNear(const Eigen::Matrix3d& rotation, EulerOrder order,
                                  const Eigen::Vector3d& previous) {
  Eigen::Vector3d first, second;
  Branches(rotation, order, &first, &second);
  first = Nearest(first, previous);
  second = Nearest(second, previous);
  return (first - previous).squaredNorm() <= (second - previous).squaredNorm() ? first : second;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
  if (rotation.determinant() < 0) {
    Eigen::Matrix3d u = svd.matrixU();
    u.col(2) *= -1;
    rotation = u * svd.matrixV().transpose();
  }
  return rotation;
}

}  // namespace mc
