#include "tools/mc-solve/smooth.h"

#include <ceres/ceres.h>
#include <ceres/evaluation_callback.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "core/util/options_check.h"
#include "core/util/parallel.h"
#include "tools/mc-solve/smooth_costs.h"

namespace mc {
namespace {

using namespace smooth_internal;  // NOLINT: this file is their one user

struct WindowRange {
  int64_t begin, keep_begin, keep_end, end;  // [begin, end) solved, [keep_begin, keep_end) kept
};

struct WindowOutcome {
  int iterations = 0;
  bool converged = false;
  double initial_cost = 0, final_cost = 0;
};

// Solves one window from the per-frame poses; writes its kept frames into q.
WindowOutcome SolveWindow(const Model& model, const SmoothOptions& options,
                          const std::vector<double>& time_s, const MarkerTargetsLoader& load,
                          const WindowRange& range, const std::vector<double>& accel_scale,
                          const std::vector<std::vector<int>>& link_support_blocks,
                          const std::vector<double>& per_frame, WindowData* data,
                          std::vector<double>* q) {
  const int dof = model.num_dof();
  const int n = static_cast<int>(range.end - range.begin);
  data->num_frames = n;
  for (int f = 0; f < n; ++f) {
    const int64_t t = range.begin + f;
    std::copy_n(&per_frame[t * dof], dof, &data->q0[static_cast<size_t>(f) * dof]);
    std::fill_n(data->Delta(f), dof, 0.0);
    load(t, &data->targets[f]);
  }

  // Joints no present marker depends on in the whole window keep their
  // per-frame values (the per-frame prior holds them): no unknowns there.
  std::vector<char> observed(data->blocks.size(), 0);
  for (int f = 0; f < n; ++f) {
    for (int m = 0; m < model.num_markers(); ++m) {
      if (!data->targets[f].row(m).allFinite() || !(model.marker(m).weight > 0)) continue;
      for (int b : link_support_blocks[model.marker(m).link]) observed[b] = 1;
    }
  }

  WindowKinematics callback(data);
  ceres::Problem::Options problem_options;
  problem_options.evaluation_callback = &callback;
  ceres::Problem problem(problem_options);
  const double sqrt_anchor = std::sqrt(options.anchor_weight);
  const Eigen::VectorXd lower = model.LowerLimits(), upper = model.UpperLimits();
  for (int f = 0; f < n; ++f) {
    for (size_t b = 0; b < data->blocks.size(); ++b) {
      if (!observed[b]) continue;
      const JointBlock& block = data->blocks[b];
      double* x = data->Delta(f) + block.first_dof;
      problem.AddParameterBlock(x, block.size);
      problem.AddResidualBlock(new AnchorCost(block.size, sqrt_anchor), nullptr, x);
      for (int i = 0; i < block.size; ++i) {
        if (block.rotation_local && i >= block.rotation_offset && i < block.rotation_offset + 3) {
          continue;
        }
        const int k = block.first_dof + i;
        const double q0 = data->Q0(f)[k];
        // A per-frame pose a hair outside a limit keeps 0 feasible.
        if (std::isfinite(lower[k]))
          problem.SetParameterLowerBound(x, i, std::min(0.0, lower[k] - q0));
        if (std::isfinite(upper[k]))
          problem.SetParameterUpperBound(x, i, std::max(0.0, upper[k] - q0));
      }
    }
  }
  std::vector<double*> blocks;
  for (int f = 0; f < n; ++f) {
    for (int m = 0; m < model.num_markers(); ++m) {
      if (!data->targets[f].row(m).allFinite() || !(model.marker(m).weight > 0)) continue;
      const std::vector<int>& support = link_support_blocks[model.marker(m).link];
      if (support.empty()) continue;  // a marker on a fixed root
      blocks.clear();
      for (int b : support) blocks.push_back(data->Delta(f) + data->blocks[b].first_dof);
      problem.AddResidualBlock(new MarkerCost(data, f, m, support), nullptr, blocks);
    }
  }
  for (int f = 1; f + 1 < n; ++f) {
    const int64_t t = range.begin + f;
    const double h1 = time_s[t] - time_s[t - 1], h2 = time_s[t + 1] - time_s[t];
    for (size_t b = 0; b < data->blocks.size(); ++b) {
      if (!observed[b]) continue;
      const JointBlock& block = data->blocks[b];
      ceres::CostFunction* cost = nullptr;
      switch (block.size) {
        case 1:
          cost = MakeAccelerationCost<1>(*data, block, accel_scale.data(), f, h1, h2);
          break;
        case 2:
          cost = MakeAccelerationCost<2>(*data, block, accel_scale.data(), f, h1, h2);
          break;
        case 3:
          cost = MakeAccelerationCost<3>(*data, block, accel_scale.data(), f, h1, h2);
          break;
        case 6:
          cost = MakeAccelerationCost<6>(*data, block, accel_scale.data(), f, h1, h2);
          break;
        default:
          MC_CHECK(false) << "a joint with " << block.size << " coordinates";
      }
      problem.AddResidualBlock(cost, nullptr, data->Delta(f - 1) + block.first_dof,
                               data->Delta(f) + block.first_dof,
                               data->Delta(f + 1) + block.first_dof);
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // CHOLMOD (as fast as Eigen's simplicial Cholesky here, measured on human41
  // and human115 windows). Eigen's, instantiated both in libceres and in this
  // project's Debug/ASan builds, freed memory across the two (bad-free).
  solver_options.sparse_linear_algebra_library_type =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ? ceres::SUITE_SPARSE
                                                                            : ceres::EIGEN_SPARSE;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  // Starting at the per-frame solution the problem is nearly quadratic.
  solver_options.function_tolerance = 1e-9;
  solver_options.parameter_tolerance = 1e-9;
  solver_options.gradient_tolerance = 1e-14;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &problem, &ceres_summary);

  WindowOutcome outcome;
  outcome.iterations = ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
  outcome.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
  outcome.initial_cost = 2 * ceres_summary.initial_cost;  // Ceres halves the sum of squares
  outcome.final_cost = 2 * ceres_summary.final_cost;
  if (ceres_summary.termination_type == ceres::FAILURE ||
      !(ceres_summary.final_cost <= ceres_summary.initial_cost)) {
    return outcome;  // keep the per-frame poses
  }
  for (int64_t t = range.keep_begin; t < range.keep_end; ++t) {
    const int f = static_cast<int>(t - range.begin);
    data->Assemble(f);
    std::copy_n(data->q.data(), dof, &(*q)[t * dof]);
  }
  return outcome;
}

}  // namespace

void SmoothOptions::Validate() const {
  auto positive = [](double value, const char* option) {
    if (!(value > 0) || !std::isfinite(value)) {
      throw OptionsError(std::string(option) + " must be a finite number > 0");
    }
  };
  positive(marker_noise_m, "--smooth-noise-mm");
  positive(rotation_accel, "--smooth-rotation-accel-rad-s2");
  positive(translation_accel, "--smooth-translation-accel-m-s2");
  if (!(anchor_weight >= 0) || !std::isfinite(anchor_weight)) {
    throw OptionsError("the smoothing anchor weight must be a finite number >= 0");
  }
  if (window_frames < 3) throw OptionsError("--smooth-window must be at least 3 frames");
  if (overlap_frames < 0) throw OptionsError("--smooth-overlap must be >= 0 frames");
  if (max_iterations < 1) throw OptionsError("--smooth-iterations must be at least 1");
  if (threads < 1) throw OptionsError("--threads must be at least 1");
}

SmoothSummary SmoothPoses(const Model& model, const SmoothOptions& options,
                          const std::vector<double>& time_s, const MarkerTargetsLoader& load,
                          std::vector<double>* q) {
  options.Validate();
  const int dof = model.num_dof();
  const int64_t T = static_cast<int64_t>(time_s.size());
  MC_CHECK(static_cast<int64_t>(q->size()) == T * dof) << "q has " << q->size() << " values";
  SmoothSummary summary;
  if (dof == 0) return summary;

  // Runs of frames with a pose, cut into windows.
  std::vector<WindowRange> windows;
  int64_t t = 0;
  while (t < T) {
    auto usable = [&](int64_t f) {
      return std::all_of(&(*q)[f * dof], &(*q)[f * dof] + dof,
                         [](double x) { return std::isfinite(x); });
    };
    if (!usable(t)) {
      ++t;
      continue;
    }
    int64_t run_end = t + 1;
    while (run_end < T && usable(run_end)) ++run_end;
    if (run_end - t >= 3) {
      for (int64_t core = t; core < run_end; core += options.window_frames) {
        const int64_t core_end = std::min<int64_t>(run_end, core + options.window_frames);
        windows.push_back({std::max<int64_t>(t, core - options.overlap_frames), core, core_end,
                           std::min<int64_t>(run_end, core_end + options.overlap_frames)});
      }
      summary.frames += run_end - t;
    }
    t = run_end;
  }
  summary.windows = static_cast<int64_t>(windows.size());
  if (windows.empty()) return summary;

  const std::vector<JointBlock> blocks = MakeJointBlocks(model);
  const std::vector<std::vector<int>> link_support_blocks = LinkSupportBlocks(model, blocks);
  std::vector<double> accel_scale(dof);
  for (int k = 0; k < dof; ++k) {
    accel_scale[k] = options.marker_noise_m /
                     (model.dof(k).rotational ? options.rotation_accel : options.translation_accel);
  }

  const int threads =
      static_cast<int>(std::min<int64_t>(options.threads, static_cast<int64_t>(windows.size())));
  const int max_frames = options.window_frames + 2 * options.overlap_frames;
  std::vector<std::unique_ptr<WindowData>> workers;
  for (int w = 0; w < threads; ++w) {
    workers.push_back(std::make_unique<WindowData>(model, blocks, max_frames));
  }
  // Windows read the per-frame poses of their overlaps: solve from a copy.
  const std::vector<double> per_frame = *q;
  std::vector<WindowOutcome> outcomes(windows.size());
  const auto start = std::chrono::steady_clock::now();
  ParallelFor(0, static_cast<int64_t>(windows.size()), threads, [&](int64_t w, int worker) {
    // Each window writes only its kept frames: disjoint.
    outcomes[w] = SolveWindow(model, options, time_s, load, windows[w], accel_scale,
                              link_support_blocks, per_frame, workers[worker].get(), q);
  });
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const WindowOutcome& o : outcomes) {
    summary.iterations += o.iterations;
    summary.windows_not_converged += o.converged ? 0 : 1;
    summary.initial_cost += o.initial_cost;
    summary.final_cost += o.final_cost;
  }
  return summary;
}

}  // namespace mc
