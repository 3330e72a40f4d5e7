#include "core/geometry/camera.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include "core/geometry/rotation.h"

// Counts heap allocations so that tests can prove the hot paths make none.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace mc {
namespace {

// The strong distortion of the brief: pronounced barrel plus tangential terms.
CameraIntrinsics StrongIntrinsics() {
  CameraIntrinsics k;
  k.fx = 1000;
  k.fy = 990;
  k.cx = 512.3;
  k.cy = 498.7;
  k.k1 = -0.3;
  k.k2 = 0.1;
  k.p1 = 1e-3;
  k.p2 = -1e-3;
  k.k3 = -0.02;
  return k;
}

Camera StrongCamera() {
  Camera camera;
  camera.id = "cam0";
  camera.width = 1024;
  camera.height = 1024;
  camera.intrinsics = StrongIntrinsics();
  // Looks roughly at the origin from 3 m away, tilted.
  const Rigid3d camera_from_world(ExpSO3(Eigen::Vector3d(0.1, -0.4, 0.25)),
                                  Eigen::Vector3d(0.2, -0.1, 3.0));
  camera.world_from_camera = camera_from_world.Inverse();
  return camera;
}

// Entry-wise comparison with a tolerance relative to the entry's size.
void ExpectJacobianNear(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numerical,
                        double tolerance, const std::string& what) {
  ASSERT_EQ(analytic.rows(), numerical.rows());
  ASSERT_EQ(analytic.cols(), numerical.cols());
  for (int r = 0; r < analytic.rows(); ++r) {
    for (int c = 0; c < analytic.cols(); ++c) {
      EXPECT_NEAR(analytic(r, c), numerical(r, c), tolerance * (1.0 + std::abs(numerical(r, c))))
          << what << " entry (" << r << ", " << c << ")\nanalytic\n"
          << analytic << "\nnumerical\n"
          << numerical;
    }
  }
}

TEST(CameraIntrinsicsTest, VectorRoundTripsInDocumentedOrder) {
  const CameraIntrinsics k = StrongIntrinsics();
  const auto v = k.ToVector();
  EXPECT_EQ(v[0], 1000);
  EXPECT_EQ(v[1], 990);
  EXPECT_EQ(v[2], 512.3);
  EXPECT_EQ(v[3], 498.7);
  EXPECT_EQ(v[4], -0.3);
  EXPECT_EQ(v[5], 0.1);
  EXPECT_EQ(v[6], 1e-3);
  EXPECT_EQ(v[7], -1e-3);
  EXPECT_EQ(v[8], -0.02);
  EXPECT_EQ(CameraIntrinsics::FromVector(v).ToVector(), v);
  EXPECT_TRUE(k.HasDistortion());
  CameraIntrinsics pinhole;
  pinhole.fx = pinhole.fy = 500;
  EXPECT_FALSE(pinhole.HasDistortion());
}

TEST(CameraTest, InImageCoversPixelEdges) {
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  EXPECT_TRUE(camera.InImage({0, 0}));
  EXPECT_TRUE(camera.InImage({-0.5, -0.5}));
  EXPECT_TRUE(camera.InImage({639.499, 479.499}));
  EXPECT_FALSE(camera.InImage({639.5, 10}));
  EXPECT_FALSE(camera.InImage({10, 479.5}));
  EXPECT_FALSE(camera.InImage({-0.501, 10}));
  EXPECT_FALSE(camera.InImage({10, -0.501}));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(camera.InImage({nan, 10}));
  EXPECT_FALSE(camera.InImage({10, nan}));
}

TEST(CameraTest, CameraFromWorldIsTheInverse) {
  const Camera camera = StrongCamera();
  const Eigen::Vector3d x(0.3, 0.2, -0.1);
  EXPECT_LT((camera.camera_from_world() * (camera.world_from_camera * x) - x).norm(), 1e-14);
  EXPECT_EQ(camera.CenterInWorld(), camera.world_from_camera.translation);
}

TEST(DistortTest, ByHand) {
  // x = 0.2, y = 0.1: r2 = 0.05, radial = 1 - 0.3 r2 + 0.1 r2^2 - 0.02 r2^3 = 0.9852475;
  // xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2) = 0.1970495 + 0.00004 - 0.00013,
  // yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y = 0.09852475 + 0.00007 - 0.00004.
  const Eigen::Vector2d distorted = Distort(StrongIntrinsics(), {0.2, 0.1});
  EXPECT_NEAR(distorted.x(), 0.1969595, 1e-15);
  EXPECT_NEAR(distorted.y(), 0.09855475, 1e-15);
}

TEST(DistortTest, IdentityWithoutDistortion) {
  CameraIntrinsics pinhole;
  pinhole.fx = pinhole.fy = 1000;
  Eigen::Matrix2d jacobian;
  EXPECT_EQ(Distort(pinhole, {0.3, -0.7}, &jacobian), Eigen::Vector2d(0.3, -0.7));
  EXPECT_EQ(jacobian, Eigen::Matrix2d::Identity());
}

TEST(DistortTest, JacobianMatchesCentralDifferences) {
  const CameraIntrinsics k = StrongIntrinsics();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> coordinate(-0.9, 0.9);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d x(coordinate(rng), coordinate(rng));
    Eigen::Matrix2d analytic;
    Distort(k, x, &analytic);
    Eigen::Matrix2d numerical;
    const double h = 1e-6;
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector2d dx = h * Eigen::Vector2d::Unit(c);
      numerical.col(c) = (Distort(k, x + dx) - Distort(k, x - dx)) / (2 * h);
    }
    ExpectJacobianNear(analytic, numerical, 1e-8, "Distort");
  }
}

TEST(ProjectCameraPointTest, ByHand) {
  // The point (0.4, 0.2, 2) has normalized coordinates (0.2, 0.1), distorted
  // as in DistortTest.ByHand; u = 1000 * 0.1969595 + 512, v = 990 * 0.09855475 + 500.
  CameraIntrinsics k = StrongIntrinsics();
  k.cx = 512;
  k.cy = 500;
  Eigen::Vector2d pixel;
  ASSERT_TRUE(ProjectCameraPoint(k, {0.4, 0.2, 2.0}, &pixel));
  EXPECT_NEAR(pixel.x(), 708.9595, 1e-12);
  EXPECT_NEAR(pixel.y(), 597.5692025, 1e-12);
}

TEST(ProjectCameraPointTest, MatchesOpenCvProjectPoints) {
  // Reference values from cv::projectPoints (OpenCV 4.6.0, C++) with rvec = tvec
  // = 0, K = [1000 0 512.3; 0 990 498.7; 0 0 1], dist = (-0.3, 0.1, 1e-3, -1e-3,
  // -0.02), computed once on the development machine.
  const CameraIntrinsics k = StrongIntrinsics();
  const Eigen::Vector3d points[] = {{0.3, -0.2, 1.5}, {-0.9, 0.7, 2.0}, {0.05, 0.6, 1.1}};
  const Eigen::Vector2d expected[] = {{708.708216142661, 369.089644012510},
                                      {100.685828125000, 815.714412343750},
                                      {553.798659539589, 995.559757148498}};
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector2d pixel;
    ASSERT_TRUE(ProjectCameraPoint(k, points[i], &pixel));
    EXPECT_LT((pixel - expected[i]).norm(), 1e-9) << i;
  }
}

TEST(ProjectToPixelTest, MatchesOpenCvProjectPointsWithPose) {
  // cv::projectPoints as above with rvec = (0.1, -0.4, 0.25), tvec = (0.2, -0.1,
  // 3.0), i.e. camera_from_world, which StrongCamera() uses.
  const Camera camera = StrongCamera();
  const Eigen::Vector3d points[] = {{0.5, 0.3, 0.2}, {-0.4, -0.6, 0.9}};
  const Eigen::Vector2d expected[] = {{656.228526528867, 576.988349275064},
                                      {421.909675928444, 259.524972635816}};
  for (int i = 0; i < 2; ++i) {
    Eigen::Vector2d pixel;
    ASSERT_TRUE(ProjectToPixel(camera, points[i], &pixel));
    EXPECT_LT((pixel - expected[i]).norm(), 1e-9) << i;
  }
}

TEST(ProjectCameraPointTest, PointJacobianMatchesCentralDifferences) {
  const CameraIntrinsics k = StrongIntrinsics();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> lateral(-0.8, 0.8);
  std::uniform_real_distribution<double> depth(0.5, 5.0);
  for (int i = 0; i < 200; ++i) {
    const double z = depth(rng);
    const Eigen::Vector3d point(lateral(rng) * z, lateral(rng) * z, z);
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, 3> analytic;
    ASSERT_TRUE(ProjectCameraPoint(k, point, &pixel, &analytic));
    Eigen::Matrix<double, 2, 3> numerical;
    const double h = 1e-6;
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector2d plus, minus;
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(c);
      ASSERT_TRUE(ProjectCameraPoint(k, point + d, &plus));
      ASSERT_TRUE(ProjectCameraPoint(k, point - d, &minus));
      numerical.col(c) = (plus - minus) / (2 * h);
    }
    ExpectJacobianNear(analytic, numerical, 1e-6, "d pixel / d point_in_camera");
  }
}

TEST(ProjectCameraPointTest, IntrinsicsJacobianMatchesCentralDifferences) {
  const CameraIntrinsics k = StrongIntrinsics();
  const auto parameters = k.ToVector();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> lateral(-0.8, 0.8);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d point(lateral(rng) * 2, lateral(rng) * 2, 2.0);
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, CameraIntrinsics::kNumParams> analytic;
    ASSERT_TRUE(ProjectCameraPoint(k, point, &pixel, nullptr, &analytic));
    Eigen::Matrix<double, 2, CameraIntrinsics::kNumParams> numerical;
    for (int c = 0; c < CameraIntrinsics::kNumParams; ++c) {
      const double h = 1e-6 * std::max(1.0, std::abs(parameters[c]));
      auto plus = parameters, minus = parameters;
      plus[c] += h;
      minus[c] -= h;
      Eigen::Vector2d pixel_plus, pixel_minus;
      ASSERT_TRUE(ProjectCameraPoint(CameraIntrinsics::FromVector(plus), point, &pixel_plus));
      ASSERT_TRUE(ProjectCameraPoint(CameraIntrinsics::FromVector(minus), point, &pixel_minus));
      numerical.col(c) = (pixel_plus - pixel_minus) / (2 * h);
    }
    ExpectJacobianNear(analytic, numerical, 1e-6, "d pixel / d intrinsics");
  }
}

TEST(ProjectToPixelTest, WorldJacobianMatchesCentralDifferences) {
  const Camera camera = StrongCamera();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d point(coordinate(rng), coordinate(rng), coordinate(rng));
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, 3> analytic;
    if (!ProjectToPixel(camera, point, &pixel, &analytic)) continue;
    Eigen::Matrix<double, 2, 3> numerical;
    const double h = 1e-6;
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector2d plus, minus;
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(c);
      ASSERT_TRUE(ProjectToPixel(camera, point + d, &plus));
      ASSERT_TRUE(ProjectToPixel(camera, point - d, &minus));
      numerical.col(c) = (plus - minus) / (2 * h);
    }
    ExpectJacobianNear(analytic, numerical, 1e-6, "d pixel / d point_in_world");
    ++checked;
  }
  EXPECT_EQ(checked, 200);  // every point in the cube is in front and in the field
}

TEST(ProjectCameraPointTest, RejectsPointsAtOrBehindTheCamera) {
  const CameraIntrinsics k = StrongIntrinsics();
  const Eigen::Vector2d sentinel(-7, -7);
  for (const Eigen::Vector3d& point :
       {Eigen::Vector3d(0.1, 0.1, 0.0), Eigen::Vector3d(0.1, 0.1, -1.0),
        Eigen::Vector3d(0.0, 0.0, 1e-10), Eigen::Vector3d(0.0, 0.0, -1e-3)}) {
    Eigen::Vector2d pixel = sentinel;
    Eigen::Matrix<double, 2, 3> jacobian = Eigen::Matrix<double, 2, 3>::Constant(5);
    EXPECT_FALSE(ProjectCameraPoint(k, point, &pixel, &jacobian)) << point.transpose();
    EXPECT_EQ(pixel, sentinel);
    EXPECT_EQ(jacobian, (Eigen::Matrix<double, 2, 3>::Constant(5)));
  }
  Eigen::Vector2d pixel;
  EXPECT_TRUE(ProjectCameraPoint(k, {0.0, 0.0, 1e-6}, &pixel));
  EXPECT_FALSE(ProjectCameraPoint(k, {0.0, 0.0, std::numeric_limits<double>::quiet_NaN()}, &pixel));

  // Behind in the world: the camera looks along its +z.
  const Camera camera = StrongCamera();
  const Eigen::Vector3d ahead = camera.world_from_camera * Eigen::Vector3d(0.1, 0.0, 2.0);
  const Eigen::Vector3d behind = camera.world_from_camera * Eigen::Vector3d(0.1, 0.0, -2.0);
  EXPECT_TRUE(ProjectToPixel(camera, ahead, &pixel));
  EXPECT_FALSE(ProjectToPixel(camera, behind, &pixel));
}

// The radius where rho * (1 + k1 rho^2 + k2 rho^4 + k3 rho^6) stops increasing,
// found by bisection on its derivative.
double FoldRadius(const CameraIntrinsics& k) {
  auto slope = [&](double r) {
    const double u = r * r;
    return 1 + 3 * k.k1 * u + 5 * k.k2 * u * u + 7 * k.k3 * u * u * u;
  };
  double lo = 0, hi = 10;
  EXPECT_LT(slope(hi), 0);
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (slope(mid) > 0 ? lo : hi) = mid;
  }
  return lo;
}

TEST(DistortionDomainTest, EndsAtTheFold) {
  const CameraIntrinsics k = StrongIntrinsics();
  const double fold = FoldRadius(k);
  EXPECT_GT(fold, 1.3);
  EXPECT_LT(fold, 1.6);
  for (double angle : {0.0, 0.7, 2.0, -2.5}) {
    const Eigen::Vector2d direction(std::cos(angle), std::sin(angle));
    EXPECT_TRUE(InDistortionDomain(k, (fold - 1e-6) * direction));
    EXPECT_FALSE(InDistortionDomain(k, (fold + 1e-6) * direction));
    EXPECT_FALSE(InDistortionDomain(k, 5.0 * direction));
  }
  CameraIntrinsics pinhole;
  EXPECT_TRUE(InDistortionDomain(pinhole, {100.0, -300.0}));
  EXPECT_FALSE(InDistortionDomain(pinhole, {std::numeric_limits<double>::infinity(), 0}));
}

TEST(DistortionDomainTest, SeesAFoldThatTheOuterSlopeHides) {
  // slope(u) = 1 - 1.8 u + 0.7 u^3 dips below zero near u = 0.93 and is positive
  // again by u = 2: a point at u = 2 is past the first fold all the same.
  CameraIntrinsics k;
  k.fx = k.fy = 500;
  k.k1 = -0.6;
  k.k3 = 0.1;
  EXPECT_TRUE(InDistortionDomain(k, {0.5, 0.0}));
  EXPECT_FALSE(InDistortionDomain(k, {std::sqrt(2.0), 0.0}));
  EXPECT_FALSE(InDistortionDomain(k, {1.0, 1.0}));
  // And a point there does not project: its pixel would be a ghost.
  Eigen::Vector2d pixel;
  EXPECT_FALSE(ProjectCameraPoint(k, {1.0, 1.0, 1.0}, &pixel));
  // The inner branch peaks at a distorted radius of ~0.503; farther out only
  // the outer, rising branch has preimages (Newton finds x ~ 1.37 for 0.743),
  // and those are refused.
  Eigen::Vector2d normalized;
  for (double radius : {0.6, 0.743, 1.5, 5.0, 20.0}) {
    EXPECT_FALSE(Undistort(k, {radius, 0.0}, &normalized)) << radius;
  }
  ASSERT_TRUE(Undistort(k, {0.3, 0.0}, &normalized));
  EXPECT_TRUE(InDistortionDomain(k, normalized));
  EXPECT_NEAR(Distort(k, normalized).x(), 0.3, 1e-14);
}

TEST(UndistortTest, InvertsDistortOverTheWholeImage) {
  // Every 8th pixel of a 1024 x 1024 strongly distorted camera, edges and corners
  // included: undistort, distort back, compare in pixels.
  const CameraIntrinsics k = StrongIntrinsics();
  std::vector<double> coordinates;
  for (int i = 0; i < 1024; i += 8) coordinates.push_back(i);
  for (double edge : {-0.5, 1023.0, 1023.5}) coordinates.push_back(edge);
  double worst = 0;
  for (double v : coordinates) {
    for (double u : coordinates) {
      const Eigen::Vector2d distorted((u - k.cx) / k.fx, (v - k.cy) / k.fy);
      Eigen::Vector2d normalized;
      ASSERT_TRUE(Undistort(k, distorted, &normalized)) << u << ", " << v;
      ASSERT_TRUE(InDistortionDomain(k, normalized));
      const Eigen::Vector2d back = Distort(k, normalized);
      worst = std::max(worst, (Eigen::Vector2d(k.fx * (back.x() - distorted.x()),
                                               k.fy * (back.y() - distorted.y())))
                                  .norm());
    }
  }
  EXPECT_LT(worst, 1e-9);  // pixels
}

TEST(UndistortTest, UndistortOfDistortIsIdentityInTheField) {
  const Camera camera = StrongCamera();
  const CameraIntrinsics& k = camera.intrinsics;
  int in_image = 0;
  for (double y = -1.0; y <= 1.0; y += 0.02) {
    for (double x = -1.0; x <= 1.0; x += 0.02) {
      const Eigen::Vector2d normalized(x, y);
      const Eigen::Vector2d distorted = Distort(k, normalized);
      if (!camera.InImage({k.fx * distorted.x() + k.cx, k.fy * distorted.y() + k.cy})) continue;
      ++in_image;
      Eigen::Vector2d back;
      ASSERT_TRUE(Undistort(k, distorted, &back)) << normalized.transpose();
      EXPECT_LT((back - normalized).norm(), 1e-12) << normalized.transpose();
    }
  }
  EXPECT_GT(in_image, 3000);
}

TEST(UndistortTest, FailsBeyondTheFold) {
  const CameraIntrinsics k = StrongIntrinsics();
  Eigen::Vector2d normalized(-7, -7);
  // Farther out than the distorted image of the fold: no preimage at all.
  const double fold = FoldRadius(k);
  const double max_distorted = Distort(k, {fold, 0}).x();
  EXPECT_FALSE(Undistort(k, {max_distorted * 1.05, 0}, &normalized));
  EXPECT_FALSE(Undistort(k, {3.0, 3.0}, &normalized));
  EXPECT_FALSE(Undistort(k, {-40.0, 25.0}, &normalized));
  EXPECT_FALSE(Undistort(k, {std::numeric_limits<double>::quiet_NaN(), 0.0}, &normalized));
  EXPECT_EQ(normalized, Eigen::Vector2d(-7, -7));
  // A point past the fold folds back inside; undistortion returns the inner
  // preimage, never the ghost's true position.
  const Eigen::Vector2d ghost(2.0, 0.0);
  ASSERT_FALSE(InDistortionDomain(k, ghost));
  const Eigen::Vector2d folded = Distort(k, ghost);
  ASSERT_TRUE(Undistort(k, folded, &normalized));
  EXPECT_LT(normalized.norm(), fold);
  EXPECT_LT((Distort(k, normalized) - folded).norm(), 1e-12);
}

TEST(UndistortTest, PinholeIsIdentity) {
  CameraIntrinsics pinhole;
  pinhole.fx = pinhole.fy = 700;
  Eigen::Vector2d normalized;
  ASSERT_TRUE(Undistort(pinhole, {3.5, -2.0}, &normalized));
  EXPECT_EQ(normalized, Eigen::Vector2d(3.5, -2.0));
}

TEST(PixelToRayTest, PassesThroughTheProjectedPoint) {
  const Camera camera = StrongCamera();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d point(coordinate(rng), coordinate(rng), coordinate(rng));
    Eigen::Vector2d pixel;
    ASSERT_TRUE(ProjectToPixel(camera, point, &pixel));
    Ray ray;
    ASSERT_TRUE(PixelToRay(camera, pixel, &ray));
    EXPECT_EQ(ray.origin, camera.CenterInWorld());
    EXPECT_NEAR(ray.direction.norm(), 1.0, 1e-15);
    EXPECT_LT(DistanceToRay(ray, point), 1e-9);
    // The half-line, not only the line: the point is in front.
    EXPECT_GT(ray.direction.dot(point - ray.origin), 0);
  }
}

TEST(PixelToRayTest, PrincipalPointLooksAlongTheOpticalAxis) {
  const Camera camera = StrongCamera();
  Ray ray;
  ASSERT_TRUE(PixelToRay(camera, {camera.intrinsics.cx, camera.intrinsics.cy}, &ray));
  const Eigen::Vector3d axis = camera.world_from_camera.rotation * Eigen::Vector3d::UnitZ();
  EXPECT_LT((ray.direction - axis).norm(), 1e-15);
  EXPECT_FALSE(PixelToRay(camera, {1e6, 1e6}, &ray));
}

TEST(ClosestPointsOfRaysTest, FindsTheCommonPerpendicular) {
  // The x axis, and a line along z through (3, 2, *): closest at x = 3 and z = 0.
  const Ray a{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)};
  const Ray b{Eigen::Vector3d(3, 2, -1), Eigen::Vector3d(0, 0, 1)};
  double s = 0, t = 0;
  ASSERT_TRUE(ClosestPointsOfRays(a, b, &s, &t));
  EXPECT_NEAR(s, 3.0, 1e-15);
  EXPECT_NEAR(t, 1.0, 1e-15);
  const Eigen::Vector3d on_a = a.origin + s * a.direction;
  const Eigen::Vector3d on_b = b.origin + t * b.direction;
  EXPECT_NEAR((on_a - on_b).norm(), 2.0, 1e-15);

  // Random skew lines: the connecting segment is perpendicular to both.
  std::mt19937 rng(6);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 100; ++i) {
    const Ray c{Eigen::Vector3d(normal(rng), normal(rng), normal(rng)),
                Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized()};
    const Ray d{Eigen::Vector3d(normal(rng), normal(rng), normal(rng)),
                Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized()};
    ASSERT_TRUE(ClosestPointsOfRays(c, d, &s, &t));
    const Eigen::Vector3d gap = (c.origin + s * c.direction) - (d.origin + t * d.direction);
    EXPECT_NEAR(gap.dot(c.direction), 0, 1e-12);
    EXPECT_NEAR(gap.dot(d.direction), 0, 1e-12);
  }
}

TEST(ClosestPointsOfRaysTest, ParallelRaysFail) {
  const Ray a{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1)};
  double s = 42, t = 43;
  EXPECT_FALSE(
      ClosestPointsOfRays(a, {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1)}, &s, &t));
  EXPECT_FALSE(
      ClosestPointsOfRays(a, {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, -1)}, &s, &t));
  EXPECT_FALSE(ClosestPointsOfRays(
      a, {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1e-8, 0, 1).normalized()}, &s, &t));
  EXPECT_EQ(s, 42);
  EXPECT_EQ(t, 43);
  EXPECT_TRUE(ClosestPointsOfRays(
      a, {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1e-4, 0, 1).normalized()}, &s, &t));
}

TEST(DistanceToRayTest, MeasuresToTheLine) {
  const Ray ray{Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(0, 1, 0)};
  EXPECT_NEAR(DistanceToRay(ray, {4, 5, 5}), 5.0, 1e-15);
  EXPECT_NEAR(DistanceToRay(ray, {4, -20, 5}), 5.0, 1e-15);  // the line runs both ways
  EXPECT_NEAR(DistanceToRay(ray, {1, 7, 1}), 0.0, 1e-15);
}

// Sum of squared distances from a point to the rays' lines.
double RayCost(const std::vector<Ray>& rays, const Eigen::Vector3d& point) {
  double cost = 0;
  for (const Ray& ray : rays) cost += std::pow(DistanceToRay(ray, point), 2);
  return cost;
}

// Rays from cameras spread around a 3 m ring towards `target`, plus `noise`
// (radians) on each direction.
std::vector<Ray> RaysTowards(const Eigen::Vector3d& target, int count, double noise,
                             std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, noise);
  std::vector<Ray> rays;
  for (int i = 0; i < count; ++i) {
    const double angle = 2 * M_PI * i / count;
    Ray ray;
    ray.origin = Eigen::Vector3d(3 * std::cos(angle), 3 * std::sin(angle), 2.0 + 0.3 * (i % 2));
    const Eigen::Vector3d direction = (target - ray.origin).normalized();
    ray.direction = (ExpSO3(Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng))) * direction)
                        .normalized();
    rays.push_back(ray);
  }
  return rays;
}

TEST(IntersectRaysTest, RecoversThePointFromNoiselessRays) {
  std::mt19937 rng(7);
  const Eigen::Vector3d target(0.3, -0.2, 1.1);
  const std::vector<Ray> rays = RaysTowards(target, 3, 0.0, &rng);
  Eigen::Vector3d point;
  ASSERT_TRUE(IntersectRays(rays.data(), 3, &point));
  EXPECT_LT((point - target).norm(), 1e-12);

  // Real camera rays as well: through the projections in two cameras.
  const Camera first = StrongCamera();
  Camera second = first;
  second.world_from_camera = Rigid3d(ExpSO3(Eigen::Vector3d(0, 0, 0.8)), Eigen::Vector3d::Zero()) *
                             first.world_from_camera;
  Ray camera_rays[2];
  for (int i = 0; i < 2; ++i) {
    const Camera& camera = i == 0 ? first : second;
    Eigen::Vector2d pixel;
    ASSERT_TRUE(ProjectToPixel(camera, target, &pixel));
    ASSERT_TRUE(PixelToRay(camera, pixel, &camera_rays[i]));
  }
  ASSERT_TRUE(IntersectRays(camera_rays, 2, &point));
  EXPECT_LT((point - target).norm(), 1e-9);
}

TEST(IntersectRaysTest, IsTheLeastSquaresPointForNoisyRays) {
  std::mt19937 rng(8);
  const Eigen::Vector3d target(-0.4, 0.5, 0.9);
  for (int count : {2, 3, 5, 10}) {
    const std::vector<Ray> rays = RaysTowards(target, count, 2e-3, &rng);
    Eigen::Vector3d point;
    ASSERT_TRUE(IntersectRays(rays.data(), count, &point));
    EXPECT_LT((point - target).norm(), 0.05);
    // The cost is quadratic in the point: its gradient vanishes at the minimum...
    const double cost = RayCost(rays, point);
    const double h = 1e-5;
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(c);
      const double gradient = (RayCost(rays, point + d) - RayCost(rays, point - d)) / (2 * h);
      EXPECT_NEAR(gradient, 0.0, 1e-9) << count << " rays";
    }
    // ... and any displacement costs more.
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d d = 1e-4 * Eigen::Vector3d(std::normal_distribution<double>()(rng),
                                                       std::normal_distribution<double>()(rng),
                                                       std::normal_distribution<double>()(rng));
      EXPECT_GT(RayCost(rays, point + d), cost);
    }
    if (count == 2) {
      // With two rays it is the midpoint of the common perpendicular.
      double s, t;
      ASSERT_TRUE(ClosestPointsOfRays(rays[0], rays[1], &s, &t));
      const Eigen::Vector3d midpoint =
          0.5 * (rays[0].origin + s * rays[0].direction + rays[1].origin + t * rays[1].direction);
      EXPECT_LT((point - midpoint).norm(), 1e-12);
    }
  }
}

TEST(IntersectRaysTest, DegenerateInputFails) {
  const Eigen::Vector3d sentinel(9, 9, 9);
  Eigen::Vector3d point = sentinel;
  std::vector<Ray> parallel;
  for (int i = 0; i < 4; ++i) {
    parallel.push_back({Eigen::Vector3d(i, 0.5 * i, 0), Eigen::Vector3d(0, 0, 1)});
  }
  EXPECT_FALSE(IntersectRays(parallel.data(), 4, &point));
  parallel[2].direction = -parallel[2].direction;  // antiparallel is still one direction
  EXPECT_FALSE(IntersectRays(parallel.data(), 4, &point));
  EXPECT_FALSE(IntersectRays(parallel.data(), 1, &point));
  EXPECT_FALSE(IntersectRays(nullptr, 0, &point));
  EXPECT_EQ(point, sentinel);
  // Direction length does not matter: unnormalised directions give the same point.
  std::mt19937 rng(9);
  std::vector<Ray> rays = RaysTowards({0.1, 0.2, 0.3}, 4, 1e-3, &rng);
  Eigen::Vector3d unit_point;
  ASSERT_TRUE(IntersectRays(rays.data(), 4, &unit_point));
  for (int i = 0; i < 4; ++i) rays[i].direction *= 0.5 + i;
  ASSERT_TRUE(IntersectRays(rays.data(), 4, &point));
  EXPECT_LT((point - unit_point).norm(), 1e-12);
}

TEST(HotPathTest, AllocatesNothing) {
  const Camera camera = StrongCamera();
  std::mt19937 rng(10);
  std::vector<Ray> rays = RaysTowards({0.1, 0.2, 0.3}, 8, 1e-3, &rng);
  const long before = g_allocations.load();
  double sum = 0;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d point(0.01 * i - 0.5, 0.2, 0.1);
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, 3> jacobian;
    Eigen::Matrix<double, 2, CameraIntrinsics::kNumParams> jacobian_intrinsics;
    ProjectToPixel(camera, point, &pixel, &jacobian);
    ProjectCameraPoint(camera.intrinsics, point + Eigen::Vector3d(0, 0, 2), &pixel, &jacobian,
                       &jacobian_intrinsics);
    Ray ray;
    PixelToRay(camera, pixel, &ray);
    Eigen::Vector3d intersection;
    IntersectRays(rays.data(), 8, &intersection);
    double s, t;
    ClosestPointsOfRays(rays[0], ray, &s, &t);
    sum += DistanceToRay(ray, intersection) + s + t + jacobian.sum() + jacobian_intrinsics.sum();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace mc
