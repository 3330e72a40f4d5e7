#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace mc {

// Cross-product matrix: Skew(a) * b == a.cross(b).
Eigen::Matrix3d Skew(const Eigen::Vector3d& a);

// The exponential map of SO(3): the rotation by |w| radians about w/|w|.
// Exact and smooth through w = 0.
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& rotation_vector);
// Its inverse: a rotation vector with norm in [0, pi].
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& rotation);

// The rotation nearest to `m` (Frobenius norm): U V^T of its SVD, with the
// reflection fixed (U's last column negated) when det(U V^T) < 0. For a
// matrix read from a file it removes the rounding; for a sum of rotations it
// is their chordal mean.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

// Right Jacobian of SO(3): Exp(w + dw) ~= Exp(w) * Exp(Jr(w) * dw). Its
// inverse maps a local (body-frame) increment back to rotation-vector space.
Eigen::Matrix3d RightJacobianSO3(const Eigen::Vector3d& rotation_vector);
Eigen::Matrix3d RightJacobianInverseSO3(const Eigen::Vector3d& rotation_vector);

// Tait-Bryan orders. The letters name the axes in the order of the angles and
// of the matrix product, as BVH channel lists do: kZXY means
// R = Rz(angles[0]) * Rx(angles[1]) * Ry(angles[2]) (intrinsic rotations: first
// about z, then the new x, then the new y).
enum class EulerOrder { kXYZ, kXZY, kYXZ, kYZX, kZXY, kZYX };

// "ZXY" <-> EulerOrder::kZXY (case-insensitive). Returns false for anything else.
bool ParseEulerOrder(const std::string& text, EulerOrder* order);
std::string ToString(EulerOrder order);
// The axis index (0 = x, 1 = y, 2 = z) of the i-th rotation of `order`.
int EulerAxis(EulerOrder order, int i);

Eigen::Matrix3d EulerToMatrix(const Eigen::Vector3d& angles, EulerOrder order);
// The principal solution: middle angle in [-pi/2, pi/2], the others in (-pi, pi].
Eigen::Vector3d MatrixToEuler(const Eigen::Matrix3d& rotation, EulerOrder order);
// The solution closest to `previous` (both solution branches, each angle shifted
// by multiples of 2 pi): unwraps angle curves from frame to frame for export.
Eigen::Vector3d MatrixToEulerNear(const Eigen::Matrix3d& rotation, EulerOrder order,
                                  const Eigen::Vector3d& previous);

// Wraps an angle into (-pi, pi].
double WrapAngle(double angle);

}  // namespace mc
