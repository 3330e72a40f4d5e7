#include "tools/mc-solve/smooth.h"

#include <ceres/ceres.h>
#include <ceres/evaluation_callback.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "core/util/parallel.h"

namespace mc {
namespace {

// One joint with coordinates: one Ceres parameter block per frame.
struct JointBlock {
  int link = -1;
  int first_dof = 0;
  int size = 0;
  int rotation_offset = -1;     // where its rotation vector starts in the block; -1: none
  bool rotation_local = false;  // unlimited: local increments; limited: additive
};

std::vector<JointBlock> MakeJointBlocks(const Model& model) {
  std::vector<JointBlock> blocks;
  for (int l = 0; l < model.num_links(); ++l) {
    const Link& link = model.link(l);
    if (link.num_dof == 0) continue;
    JointBlock block;
    block.link = l;
    block.first_dof = link.first_dof;
    block.size = link.num_dof;
    if (link.joint.type == JointType::kBall || link.joint.type == JointType::kFree) {
      block.rotation_offset = link.joint.type == JointType::kFree ? 3 : 0;
      bool limited = false;
      for (int k = 0; k < 3; ++k) {
        const Dof& dof = model.dof(block.first_dof + block.rotation_offset + k);
        limited |= std::isfinite(dof.lower) || std::isfinite(dof.upper);
      }
      // As in SolveMarkerIk: a box on rotation-vector coordinates makes them
      // the unknowns, so that the box is a bound.
      block.rotation_local = !limited;
    }
    blocks.push_back(block);
  }
  return blocks;
}

// A window's data and the scratch to evaluate it, sized once per thread for
// the longest window.
struct WindowData {
  WindowData(const Model& model_in, const std::vector<JointBlock>& blocks_in, int max_frames)
      : model(model_in),
        blocks(blocks_in),
        q0(static_cast<size_t>(max_frames) * model_in.num_dof()),
        delta(q0.size()),
        targets(max_frames, MarkerPositions(model_in.num_markers(), 3)),
        kinematics(max_frames, KinematicsData(model_in)),
        jr(static_cast<size_t>(max_frames) * blocks_in.size(), Eigen::Matrix3d::Identity()),
        q(model_in.num_dof()),
        v(model_in.num_dof()),
        jacobian(3, model_in.num_dof()) {
    for (const JointBlock& b : blocks) {
      if (b.rotation_offset >= 0 && !b.rotation_local) {
        for (int k = 0; k < 3; ++k)
          additive_rotation.push_back(b.first_dof + b.rotation_offset + k);
      }
    }
  }

  const double* Q0(int f) const { return &q0[static_cast<size_t>(f) * model.num_dof()]; }
  double* Delta(int f) { return &delta[static_cast<size_t>(f) * model.num_dof()]; }

  // q = q0_f (+) delta_f: Integrate moves every coordinate but the limited
  // rotation vectors, which add.
  void Assemble(int f) {
    const int dof = model.num_dof();
    const Eigen::Map<const Eigen::VectorXd> q0_f(Q0(f), dof);
    v = Eigen::Map<const Eigen::VectorXd>(Delta(f), dof);
    for (int i : additive_rotation) v[i] = 0;
    Integrate(model, q0_f, v, q);
    for (int i : additive_rotation) q[i] = q0_f[i] + Delta(f)[i];
  }

  // Forward kinematics and rotation Jacobians of every frame at the current
  // unknowns.
  void Evaluate() {
    for (int f = 0; f < num_frames; ++f) {
      Assemble(f);
      ForwardKinematics(model, q, &kinematics[f]);
      for (size_t b = 0; b < blocks.size(); ++b) {
        const JointBlock& block = blocks[b];
        if (block.rotation_offset < 0) continue;
        const int i = block.first_dof + block.rotation_offset;
        // d Exp(x) / dx in local increments: x is the local increment (Exp(r0)
        // Exp(d)) or the coordinates themselves.
        const Eigen::Vector3d x =
            block.rotation_local ? Eigen::Vector3d(Delta(f) + i) : Eigen::Vector3d(q.data() + i);
        jr[f * blocks.size() + b] = RightJacobianSO3(x);
      }
    }
  }

  const Model& model;
  const std::vector<JointBlock>& blocks;
  int num_frames = 0;
  std::vector<double> q0, delta;  // num_frames x dof, row-major
  std::vector<MarkerPositions> targets;
  std::vector<KinematicsData> kinematics;
  std::vector<Eigen::Matrix3d> jr;  // per frame and block
  std::vector<int> additive_rotation;
  Eigen::VectorXd q, v;
  Jacobian3X jacobian;
};

class WindowKinematics final : public ceres::EvaluationCallback {
 public:
  explicit WindowKinematics(WindowData* data) : data_(data) {}
  void PrepareForEvaluation(bool /*evaluate_jacobians*/, bool new_evaluation_point) override {
    if (new_evaluation_point || !valid_) data_->Evaluate();
    valid_ = true;
  }

 private:
  WindowData* data_;
  bool valid_ = false;
};

// sqrt(w) (marker(q_f) - target): 3 residuals (m) on the joints of the marker
// link's support, read from the kinematics WindowKinematics computed.
class MarkerCost final : public ceres::CostFunction {
 public:
  MarkerCost(WindowData* data, int frame, int marker, std::vector<int> support_blocks)
      : data_(data),
        frame_(frame),
        marker_(marker),
        sqrt_weight_(std::sqrt(data->model.marker(marker).weight)),
        support_blocks_(std::move(support_blocks)) {
    set_num_residuals(3);
    for (int b : support_blocks_) mutable_parameter_block_sizes()->push_back(data->blocks[b].size);
  }

  bool Evaluate(double const* const* /*parameters*/, double* residuals,
                double** jacobians) const override {
    const KinematicsData& fk = data_->kinematics[frame_];
    const Eigen::Vector3d r = sqrt_weight_ * (fk.marker_in_world[marker_] -
                                              data_->targets[frame_].row(marker_).transpose());
    residuals[0] = r[0];
    residuals[1] = r[1];
    residuals[2] = r[2];
    if (jacobians == nullptr) return true;
    const int columns =
        static_cast<int>(data_->model.LinkSupport(data_->model.marker(marker_).link).size());
    Jacobian3X& j = data_->jacobian;
    MarkerJacobianCompact(data_->model, fk, marker_, j.leftCols(columns));
    int offset = 0;
    const size_t num_blocks = data_->blocks.size();
    for (size_t s = 0; s < support_blocks_.size(); ++s) {
      const JointBlock& block = data_->blocks[support_blocks_[s]];
      if (jacobians[s] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> out(jacobians[s], 3,
                                                                                  block.size);
        out = sqrt_weight_ * j.middleCols(offset, block.size);
        if (block.rotation_offset >= 0) {
          out.middleCols<3>(block.rotation_offset) =
              sqrt_weight_ * j.middleCols<3>(offset + block.rotation_offset) *
              data_->jr[frame_ * num_blocks + support_blocks_[s]];
        }
      }
      offset += block.size;
    }
    return true;
  }

 private:
  WindowData* data_;
  int frame_, marker_;
  double sqrt_weight_;
  std::vector<int> support_blocks_;
};

// The second difference of one joint over frames f-1, f, f+1, as an
// acceleration (rad/s^2, m/s^2) times marker_noise / expected acceleration
// (m). Rotation vectors: the change of the local angular step,
// Log(R_f^-1 R_f+1) / h2 - Log(R_f-1^-1 R_f) / h1; both steps are the same
// vector in either frame (a rotation leaves its own axis fixed).
template <int N>
struct AccelerationCost {
  template <typename T>
  bool operator()(const T* d0, const T* d1, const T* d2, T* residual) const {
    const T* d[3] = {d0, d1, d2};
    const double to_accel = 2.0 / (h1 + h2);
    for (int i = 0; i < N; ++i) {
      if (rotation_offset >= 0 && i >= rotation_offset && i < rotation_offset + 3) continue;
      const T x0 = q0[0][i] + d[0][i], x1 = q0[1][i] + d[1][i], x2 = q0[2][i] + d[2][i];
      residual[i] = scale[i] * to_accel * ((x2 - x1) / h2 - (x1 - x0) / h1);
    }
    if constexpr (N >= 3) {  // a ball or free joint
      if (rotation_offset < 0) return true;
      T rotation[3][4];
      for (int k = 0; k < 3; ++k) {
        const T* dk = d[k] + rotation_offset;
        if (rotation_local) {
          T base[4], step[4];
          for (int c = 0; c < 4; ++c) base[c] = T(base_quaternion[k][c]);
          ceres::AngleAxisToQuaternion(dk, step);
          ceres::QuaternionProduct(base, step, rotation[k]);
        } else {
          T r[3];
          for (int c = 0; c < 3; ++c) r[c] = q0[k][rotation_offset + c] + dk[c];
          ceres::AngleAxisToQuaternion(r, rotation[k]);
        }
      }
      T step[2][3];
      for (int s = 0; s < 2; ++s) {
        const T* a = rotation[s];
        const T inverse[4] = {a[0], -a[1], -a[2], -a[3]};
        T relative[4];
        ceres::QuaternionProduct(inverse, rotation[s + 1], relative);
        ceres::QuaternionToAngleAxis(relative, step[s]);
      }
      for (int c = 0; c < 3; ++c) {
        const int i = rotation_offset + c;
        residual[i] = scale[i] * to_accel * (step[1][c] / h2 - step[0][c] / h1);
      }
    }
    return true;
  }

  double q0[3][N];
  double base_quaternion[3][4];  // Exp(r0) of each frame, local rotation blocks
  double scale[N];
  int rotation_offset = -1;
  bool rotation_local = false;
  double h1 = 0, h2 = 0;  // s from f-1 to f and from f to f+1
};

template <int N>
ceres::CostFunction* MakeAccelerationCost(const WindowData& data, const JointBlock& block,
                                          const double* scale, int f, double h1, double h2) {
  auto* cost = new AccelerationCost<N>;
  cost->rotation_offset = block.rotation_offset;
  cost->rotation_local = block.rotation_local;
  cost->h1 = h1;
  cost->h2 = h2;
  for (int k = 0; k < 3; ++k) {
    const double* q0 = data.Q0(f - 1 + k) + block.first_dof;
    for (int i = 0; i < N; ++i) cost->q0[k][i] = q0[i];
    if constexpr (N >= 3) {
      if (block.rotation_offset >= 0) {
        ceres::AngleAxisToQuaternion(q0 + block.rotation_offset, cost->base_quaternion[k]);
      }
    }
  }
  for (int i = 0; i < N; ++i) cost->scale[i] = scale[block.first_dof + i];
  return new ceres::AutoDiffCostFunction<AccelerationCost<N>, N, N, N, N>(cost);
}

// sqrt(anchor_weight) * increment: keeps unobserved joints where the per-frame
// solve left them.
class AnchorCost final : public ceres::CostFunction {
 public:
  AnchorCost(int size, double sqrt_weight) : sqrt_weight_(sqrt_weight) {
    set_num_residuals(size);
    mutable_parameter_block_sizes()->push_back(size);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int n = num_residuals();
    for (int i = 0; i < n; ++i) residuals[i] = sqrt_weight_ * parameters[0][i];
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      std::fill(jacobians[0], jacobians[0] + n * n, 0.0);
      for (int i = 0; i < n; ++i) jacobians[0][i * n + i] = sqrt_weight_;
    }
    return true;
  }

 private:
  double sqrt_weight_;
};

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
  // Eigen's simplicial Cholesky: as fast as CHOLMOD here (measured on
  // human41 and human115 windows), and no OpenMP threads of its own to
  // compete with the windows solved in parallel.
  solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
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
      throw UsageError(std::string(option) + " must be a finite number > 0");
    }
  };
  positive(marker_noise_m, "--smooth-noise-mm");
  positive(rotation_accel, "--smooth-rotation-accel");
  positive(translation_accel, "--smooth-translation-accel");
  if (!(anchor_weight >= 0) || !std::isfinite(anchor_weight)) {
    throw UsageError("the smoothing anchor weight must be a finite number >= 0");
  }
  if (window_frames < 3) throw UsageError("--smooth-window must be at least 3 frames");
  if (overlap_frames < 0) throw UsageError("--smooth-overlap must be >= 0 frames");
  if (max_iterations < 1) throw UsageError("--smooth-iterations must be at least 1");
  if (threads < 1) throw UsageError("--threads must be at least 1");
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
  std::vector<int> block_of_link(model.num_links(), -1);
  for (size_t b = 0; b < blocks.size(); ++b) block_of_link[blocks[b].link] = static_cast<int>(b);
  std::vector<std::vector<int>> link_support_blocks(model.num_links());
  for (int l = 0; l < model.num_links(); ++l) {
    for (int k : model.LinkSupport(l)) {
      const int b = block_of_link[model.dof(k).link];
      if (link_support_blocks[l].empty() || link_support_blocks[l].back() != b) {
        link_support_blocks[l].push_back(b);
      }
    }
  }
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
