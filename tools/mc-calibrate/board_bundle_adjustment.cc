#include "tools/mc-calibrate/board_bundle_adjustment.h"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "core/util/statistics.h"

namespace mc {
namespace {

using Block = Eigen::Matrix<double, 6, 1>;  // [rotation vector, translation]

Block ToBlock(const Rigid3d& b_from_a) {
  Block block;
  block.head<3>() = LogSO3(b_from_a.RotationMatrix());
  block.tail<3>() = b_from_a.translation;
  return block;
}

Rigid3d FromBlock(const double* block) {
  return Rigid3d(ExpSO3(Eigen::Vector3d(block[0], block[1], block[2])),
                 Eigen::Vector3d(block[3], block[4], block[5]));
}

// Parameter blocks: camera_from_world [r t], world_from_board [r t].
class BoardCornerCost final : public ceres::SizedCostFunction<2, 6, 6> {
 public:
  BoardCornerCost(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& corner_in_board,
                  const Eigen::Vector2d& pixel)
      : intrinsics_(intrinsics), corner_(corner_in_board), pixel_(pixel) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Vector3d> camera_r(parameters[0]);
    const Eigen::Map<const Eigen::Vector3d> camera_t(parameters[0] + 3);
    const Eigen::Map<const Eigen::Vector3d> board_r(parameters[1]);
    const Eigen::Map<const Eigen::Vector3d> board_t(parameters[1] + 3);
    const Eigen::Matrix3d camera_rotation = ExpSO3(camera_r);
    const Eigen::Matrix3d board_rotation = ExpSO3(board_r);
    const Eigen::Vector3d in_world = board_rotation * corner_ + board_t;
    const Eigen::Vector3d in_camera = camera_rotation * in_world + camera_t;
    Eigen::Vector2d projected;
    Eigen::Matrix<double, 2, 3> d_pixel_d_camera;
    if (!ProjectCameraPoint(intrinsics_, in_camera, &projected,
                            jacobians ? &d_pixel_d_camera : nullptr)) {
      return false;
    }
    Eigen::Map<Eigen::Vector2d> residual(residuals);
    residual = projected - pixel_;
    if (!jacobians) return true;
    using RowMajor2x6 = Eigen::Matrix<double, 2, 6, Eigen::RowMajor>;
    // Exp(r + dr) ~= Exp(r) Exp(Jr(r) dr): d(R x)/dr = -R [x]x Jr(r).
    if (jacobians[0]) {
      RowMajor2x6 j;
      j.leftCols<3>() =
          -d_pixel_d_camera * camera_rotation * Skew(in_world) * RightJacobianSO3(camera_r);
      j.rightCols<3>() = d_pixel_d_camera;
      Eigen::Map<RowMajor2x6> out(jacobians[0]);
      out = j;
    }
    if (jacobians[1]) {
      const Eigen::Matrix<double, 2, 3> d_pixel_d_world = d_pixel_d_camera * camera_rotation;
      RowMajor2x6 j;
      j.leftCols<3>() =
          -d_pixel_d_world * board_rotation * Skew(corner_) * RightJacobianSO3(board_r);
      j.rightCols<3>() = d_pixel_d_world;
      Eigen::Map<RowMajor2x6> out(jacobians[1]);
      out = j;
    }
    return true;
  }

 private:
  CameraIntrinsics intrinsics_;
  Eigen::Vector3d corner_;
  Eigen::Vector2d pixel_;
};

double Rms(const std::vector<double>& squared) {
  if (squared.empty()) return 0;
  double sum = 0;
  for (double s : squared) sum += s;
  return std::sqrt(sum / squared.size());
}

}  // namespace

ceres::CostFunction* MakeBoardCornerCost(const CameraIntrinsics& intrinsics,
                                         const Eigen::Vector3d& corner_in_board,
                                         const Eigen::Vector2d& pixel) {
  return new BoardCornerCost(intrinsics, corner_in_board, pixel);
}

void BoardBundleOptions::Validate() const {
  if (!(huber_px > 0)) throw UsageError("huber_px must be > 0");
  if (!(outlier_sigmas > 1)) throw UsageError("outlier_sigmas must be > 1");
  if (max_rounds < 1) throw UsageError("max_rounds must be >= 1");
  if (max_iterations < 1) throw UsageError("max_iterations must be >= 1");
}

BoardBundle MakeBoardBundle(const std::vector<Camera>& cameras,
                            const std::vector<BoardObservation>& observations,
                            const TriangulatedCorners& triangulated, int* moments_left_out) {
  BoardBundle bundle;
  bundle.cameras = cameras;
  std::map<int, int> camera_index;  // caliscope port -> index
  for (size_t i = 0; i < cameras.size(); ++i) {
    const std::string& id = cameras[i].id;
    if (id.size() > 3 && id.compare(0, 3, "cam") == 0) {
      camera_index[std::atoi(id.c_str() + 3)] = static_cast<int>(i);
    }
  }
  // One board pose per moment, from the board's corners fitted to the
  // triangulated ones (rigid, Umeyama without scale).
  std::map<int, std::map<int, Eigen::Vector3d>> board_corners;  // sync -> corner -> in board
  for (const BoardObservation& o : observations)
    board_corners[o.sync_index][o.corner] = o.corner_in_board;
  std::map<int, int> board_index;
  int left_out = 0;
  for (const auto& [sync, corners] : board_corners) {
    std::vector<Eigen::Vector3d> from, to;
    for (const auto& [corner, in_board] : corners) {
      const auto it = triangulated.find({sync, corner});
      if (it == triangulated.end()) continue;
      from.push_back(in_board);
      to.push_back(it->second);
    }
    if (from.size() < 4) {
      ++left_out;
      continue;
    }
    Eigen::Matrix3Xd a(3, from.size()), b(3, from.size());
    for (size_t i = 0; i < from.size(); ++i) a.col(i) = from[i], b.col(i) = to[i];
    const Eigen::Matrix4d fit = Eigen::umeyama(a, b, false);
    board_index[sync] = static_cast<int>(bundle.world_from_board.size());
    bundle.board_sync_index.push_back(sync);
    bundle.world_from_board.emplace_back(Eigen::Matrix3d(fit.topLeftCorner<3, 3>()),
                                         Eigen::Vector3d(fit.topRightCorner<3, 1>()));
  }
  for (const BoardObservation& o : observations) {
    const auto camera = camera_index.find(o.camera);
    const auto board = board_index.find(o.sync_index);
    if (camera == camera_index.end() || board == board_index.end()) continue;
    bundle.observations.push_back(
        {camera->second, board->second, o.corner_in_board, o.pixel, true});
  }
  if (moments_left_out) *moments_left_out = left_out;
  return bundle;
}

Eigen::Vector2d BoardResidual(const BoardBundle& bundle, const BoardBundle::Observation& o) {
  const Camera& camera = bundle.cameras[o.camera];
  const Eigen::Vector3d in_camera =
      camera.camera_from_world() * (bundle.world_from_board[o.board] * o.corner_in_board);
  Eigen::Vector2d pixel;
  if (!ProjectCameraPoint(camera.intrinsics, in_camera, &pixel)) {
    return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return pixel - o.pixel;
}

BoardBundleSummary AdjustBoardBundle(const BoardBundleOptions& options, BoardBundle* bundle) {
  options.Validate();
  MC_CHECK(options.fixed_camera >= 0 &&
           options.fixed_camera < static_cast<int>(bundle->cameras.size()));
  BoardBundleSummary summary;
  summary.observations = static_cast<int64_t>(bundle->observations.size());
  {
    std::vector<double> squared;
    for (const auto& o : bundle->observations) {
      const double e = BoardResidual(*bundle, o).squaredNorm();
      if (std::isfinite(e)) squared.push_back(e);
    }
    summary.initial_rms_px = Rms(squared);
  }
  std::vector<Block> camera_blocks, board_blocks;
  for (const Camera& c : bundle->cameras) camera_blocks.push_back(ToBlock(c.camera_from_world()));
  for (const Rigid3d& b : bundle->world_from_board) board_blocks.push_back(ToBlock(b));

  for (int round = 0; round < options.max_rounds; ++round) {
    ceres::Problem problem;
    for (const auto& o : bundle->observations) {
      if (!o.inlier) continue;
      problem.AddResidualBlock(
          new BoardCornerCost(bundle->cameras[o.camera].intrinsics, o.corner_in_board, o.pixel),
          new ceres::HuberLoss(options.huber_px), camera_blocks[o.camera].data(),
          board_blocks[o.board].data());
    }
    if (problem.HasParameterBlock(camera_blocks[options.fixed_camera].data())) {
      problem.SetParameterBlockConstant(camera_blocks[options.fixed_camera].data());
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_SCHUR;
    solver.max_num_iterations = options.max_iterations;
    // One thread: Ceres's threaded Schur elimination adds into the reduced
    // matrix in whatever order the threads reach it, so two runs of the same
    // calibration differed in their last digits (measured no slower here).
    solver.num_threads = 1;
    solver.function_tolerance = 1e-10;
    solver.parameter_tolerance = 1e-10;
    solver.gradient_tolerance = 1e-12;
    auto* ordering = new ceres::ParameterBlockOrdering;
    for (Block& b : board_blocks) {
      if (problem.HasParameterBlock(b.data())) ordering->AddElementToGroup(b.data(), 0);
    }
    for (Block& c : camera_blocks) {
      if (problem.HasParameterBlock(c.data())) ordering->AddElementToGroup(c.data(), 1);
    }
    solver.linear_solver_ordering.reset(ordering);
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(solver, &problem, &ceres_summary);
    ++summary.rounds;
    summary.iterations += static_cast<int>(ceres_summary.iterations.size());
    summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
    summary.message = ceres_summary.BriefReport();

    for (size_t i = 0; i < bundle->cameras.size(); ++i) {
      bundle->cameras[i].world_from_camera = FromBlock(camera_blocks[i].data()).Inverse();
    }
    for (size_t i = 0; i < board_blocks.size(); ++i) {
      bundle->world_from_board[i] = FromBlock(board_blocks[i].data());
    }
    // Outliers: residual lengths beyond outlier_sigmas robust SDs (MAD of the
    // length about 0, scaled for a 2D Gaussian's length: median = 1.1774 sigma).
    std::vector<double> lengths;
    for (const auto& o : bundle->observations) {
      if (o.inlier) lengths.push_back(BoardResidual(*bundle, o).norm());
    }
    const double sigma = lengths.empty() ? 0 : MedianInPlace(std::span<double>(lengths)) / 1.1774;
    int dropped = 0;
    for (auto& o : bundle->observations) {
      const double e = BoardResidual(*bundle, o).norm();
      if (o.inlier && !(e <= options.outlier_sigmas * sigma)) {
        o.inlier = false;
        ++dropped;
      }
    }
    summary.outliers += dropped;
    if (dropped == 0) break;
  }
  std::vector<double> all;
  std::vector<std::vector<double>> per_camera(bundle->cameras.size());
  for (const auto& o : bundle->observations) {
    if (!o.inlier) continue;
    const double e = BoardResidual(*bundle, o).squaredNorm();
    all.push_back(e);
    per_camera[o.camera].push_back(e);
  }
  summary.final_rms_px = Rms(all);
  for (const auto& c : per_camera) summary.camera_rms_px.push_back(Rms(c));
  return summary;
}

double PerViewBoardFitRms(const BoardBundle& bundle, int camera, int min_corners) {
  const CameraIntrinsics& k = bundle.cameras[camera].intrinsics;
  const cv::Matx33d matrix(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const std::vector<double> distortion = {k.k1, k.k2, k.p1, k.p2, k.k3};
  std::map<int, std::pair<std::vector<cv::Point3d>, std::vector<cv::Point2d>>> views;
  for (const auto& o : bundle.observations) {
    if (o.camera != camera) continue;
    auto& [object, image] = views[o.board];
    object.emplace_back(o.corner_in_board.x(), o.corner_in_board.y(), o.corner_in_board.z());
    image.emplace_back(o.pixel.x(), o.pixel.y());
  }
  std::vector<double> squared;
  for (const auto& [board, view] : views) {
    const auto& [object, image] = view;
    if (static_cast<int>(object.size()) < min_corners) continue;
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(object, image, matrix, distortion, rvec, tvec)) continue;
    cv::solvePnPRefineLM(object, image, matrix, distortion, rvec, tvec);
    std::vector<cv::Point2d> projected;
    cv::projectPoints(object, rvec, tvec, matrix, distortion, projected);
    for (size_t i = 0; i < image.size(); ++i) {
      const cv::Point2d d = projected[i] - image[i];
      squared.push_back(d.dot(d));
    }
  }
  return Rms(squared);
}

}  // namespace mc
