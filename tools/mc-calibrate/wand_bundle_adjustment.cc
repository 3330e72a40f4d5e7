#include "tools/mc-calibrate/wand_bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <ceres/sphere_manifold.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/statistics.h"
#include "tools/mc-calibrate/wand_reprojection_cost.h"

namespace mc {
namespace {

// A 2D Gaussian residual's norm has median sigma * sqrt(2 ln 2).
constexpr double kMedianNormPerSigma = 1.1774100225154747;

}  // namespace

void WandBundleAdjustmentOptions::Validate() const {
  if (!(initial_loss_scale_px > 0)) throw UsageError("initial_loss_scale_px must be > 0");
  if (!(outlier_sigmas > 1)) throw UsageError("--outlier-sigmas must be > 1");
  if (!(min_outlier_threshold_px >= 0)) throw UsageError("min_outlier_threshold_px must be >= 0");
  if (max_rounds < 1) throw UsageError("--rounds must be >= 1");
  if (max_iterations < 1) throw UsageError("--iterations must be >= 1");
}

double WandResidualPx(const WandBundle& bundle, const Wand& wand, const WandObservation& o) {
  const Camera& camera = bundle.cameras[o.camera];
  const Eigen::Matrix<double, 6, 1>& pose = bundle.wand_poses[o.wand];
  const Eigen::Vector3d point = pose.head<3>() + wand.marker_position_m[o.marker] * pose.tail<3>();
  Eigen::Vector2d pixel;
  if (!ProjectToPixel(camera, point, &pixel)) return std::numeric_limits<double>::quiet_NaN();
  return (pixel - o.pixel).norm();
}

void AdjustWandBundle(const Wand& wand, const WandBundleAdjustmentOptions& options,
                      WandBundle* bundle, WandBundleAdjustmentSummary* summary) {
  options.Validate();
  MC_CHECK(bundle->fixed_camera >= 0 &&
           bundle->fixed_camera < static_cast<int>(bundle->cameras.size()));
  WandBundleAdjustmentSummary local;
  const int C = static_cast<int>(bundle->cameras.size());
  // One buffer, every camera's pose and then every camera's intrinsics: Ceres
  // orders the blocks of an elimination group by address (a std::set of
  // pointers) and sums the Schur complement in that order, so blocks in two
  // separate allocations made the last digits depend on the heap's layout.
  std::vector<double> block_storage(static_cast<size_t>(C) * (6 + 9));
  std::vector<Eigen::Map<Eigen::Matrix<double, 6, 1>>> camera_blocks;
  std::vector<Eigen::Map<Eigen::Matrix<double, 9, 1>>> intrinsics_blocks;
  for (int c = 0; c < C; ++c) {
    camera_blocks.emplace_back(block_storage.data() + 6 * c);
    intrinsics_blocks.emplace_back(block_storage.data() + 6 * C + 9 * c);
  }
  for (int c = 0; c < C; ++c) {
    camera_blocks[c] = CameraPoseToBlock(bundle->cameras[c].world_from_camera);
    intrinsics_blocks[c] = bundle->cameras[c].intrinsics.ToVector();
  }
  for (auto& pose : bundle->wand_poses) pose.tail<3>().normalize();
  for (WandObservation& o : bundle->observations) {
    if (!std::isfinite(WandResidualPx(*bundle, wand, o))) o.outlier = true;
  }
  std::vector<int> fixed_intrinsics;
  if (!options.refine_focal_length) fixed_intrinsics.insert(fixed_intrinsics.end(), {0, 1});
  if (!options.refine_principal_point) fixed_intrinsics.insert(fixed_intrinsics.end(), {2, 3});
  if (!options.refine_distortion) fixed_intrinsics.insert(fixed_intrinsics.end(), {4, 5, 6, 7});
  if (!options.refine_k3) fixed_intrinsics.push_back(8);

  auto rms_of_inliers = [&] {
    double sum = 0;
    int64_t n = 0;
    for (const WandObservation& o : bundle->observations) {
      if (o.outlier) continue;
      const double r = WandResidualPx(*bundle, wand, o);
      sum += r * r;
      ++n;
    }
    return n > 0 ? std::sqrt(sum / n) : 0.0;
  };
  local.observations = static_cast<int64_t>(bundle->observations.size());
  local.initial_rms_px = rms_of_inliers();

  double loss_scale = options.initial_loss_scale_px;
  for (int round = 0; round < options.max_rounds; ++round) {
    ceres::Problem::Options problem_options;
    problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    auto* ordering = new ceres::ParameterBlockOrdering;
    std::vector<uint8_t> wand_used(bundle->wand_poses.size(), 0);
    std::vector<uint8_t> camera_used(C, 0);
    for (const WandObservation& o : bundle->observations) {
      if (o.outlier) continue;
      problem.AddResidualBlock(new WandReprojectionCost(o.pixel, wand.marker_position_m[o.marker]),
                               new ceres::HuberLoss(loss_scale), camera_blocks[o.camera].data(),
                               intrinsics_blocks[o.camera].data(),
                               bundle->wand_poses[o.wand].data());
      wand_used[o.wand] = 1;
      camera_used[o.camera] = 1;
    }
    for (size_t w = 0; w < bundle->wand_poses.size(); ++w) {
      if (!wand_used[w]) continue;
      double* block = bundle->wand_poses[w].data();
      problem.SetManifold(
          block, new ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::SphereManifold<3>>(
                     ceres::EuclideanManifold<3>(), ceres::SphereManifold<3>()));
      ordering->AddElementToGroup(block, 0);
    }
    for (int c = 0; c < C; ++c) {
      if (!camera_used[c]) continue;
      ordering->AddElementToGroup(camera_blocks[c].data(), 1);
      ordering->AddElementToGroup(intrinsics_blocks[c].data(), 1);
      if (c == bundle->fixed_camera || !options.refine_extrinsics)
        problem.SetParameterBlockConstant(camera_blocks[c].data());
      if (fixed_intrinsics.size() == 9) {
        problem.SetParameterBlockConstant(intrinsics_blocks[c].data());
      } else if (!fixed_intrinsics.empty()) {
        problem.SetManifold(intrinsics_blocks[c].data(),
                            new ceres::SubsetManifold(9, fixed_intrinsics));
      }
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_SCHUR;
    solver.linear_solver_ordering.reset(ordering);
    solver.max_num_iterations = options.max_iterations;
    // One thread: Ceres's threaded Schur elimination adds into the reduced
    // matrix in whatever order the threads reach it, so two runs of the same
    // calibration differed in their last digits (measured no slower here).
    solver.num_threads = 1;
    solver.function_tolerance = 1e-14;
    solver.gradient_tolerance = 1e-14;
    solver.parameter_tolerance = 1e-12;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(solver, &problem, &ceres_summary);
    for (int c = 0; c < C; ++c) {
      bundle->cameras[c].world_from_camera = CameraPoseFromBlock(camera_blocks[c].data());
      bundle->cameras[c].intrinsics = CameraIntrinsics::FromVector(intrinsics_blocks[c]);
    }
    local.rounds = round + 1;
    local.iterations += static_cast<int>(ceres_summary.iterations.size());
    local.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
    local.message = ceres_summary.message;

    // Robust SD from the median residual of the inliers, then drop what
    // stands out; stop when nothing new is dropped.
    std::vector<double> residuals;
    residuals.reserve(bundle->observations.size());
    for (const WandObservation& o : bundle->observations) {
      if (!o.outlier) residuals.push_back(WandResidualPx(*bundle, wand, o));
    }
    const double sigma = Median(residuals, 0.0) / kMedianNormPerSigma;
    const double threshold =
        std::max(options.outlier_sigmas * sigma, options.min_outlier_threshold_px);
    local.outlier_threshold_px = threshold;
    int64_t dropped = 0;
    for (WandObservation& o : bundle->observations) {
      if (o.outlier) continue;
      const double r = WandResidualPx(*bundle, wand, o);
      if (!(r <= threshold)) {
        o.outlier = true;
        ++dropped;
      }
    }
    MC_LOG(kDebug) << "bundle adjustment round " << round + 1 << ": "
                   << ceres_summary.iterations.size() << " iterations, robust SD " << sigma
                   << " px, " << dropped << " observations dropped (threshold " << threshold
                   << " px)";
    loss_scale = std::max(3 * sigma, 1e-3);
    if (dropped == 0 && round > 0) break;
  }
  for (const WandObservation& o : bundle->observations) local.outliers += o.outlier;
  local.final_rms_px = rms_of_inliers();
  if (summary) *summary = local;
}

}  // namespace mc
