#pragma once

// The pieces of mc-solve --smooth's window problem (smooth.h), in a header of
// their own so that tests can check them (analytic Jacobians against
// numerical ones): the joint blocks, the window's data with its forward
// kinematics, and the marker, acceleration and anchor costs.

#include <ceres/ceres.h>
#include <ceres/evaluation_callback.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "core/geometry/rotation.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"
#include "core/util/error.h"

namespace mc::smooth_internal {

// One joint with coordinates: one Ceres parameter block per frame.
struct JointBlock {
  int link = -1;
  int first_dof = 0;
  int size = 0;
  int rotation_offset = -1;     // where its rotation vector starts in the block; -1: none
  bool rotation_local = false;  // unlimited: local increments; limited: additive
};

inline std::vector<JointBlock> MakeJointBlocks(const Model& model) {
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

// Per link, the blocks of its support (ascending): the parameter blocks of a
// marker on it.
inline std::vector<std::vector<int>> LinkSupportBlocks(const Model& model,
                                                       const std::vector<JointBlock>& blocks) {
  std::vector<int> block_of_link(model.num_links(), -1);
  for (size_t b = 0; b < blocks.size(); ++b) block_of_link[blocks[b].link] = static_cast<int>(b);
  std::vector<std::vector<int>> support_blocks(model.num_links());
  for (int l = 0; l < model.num_links(); ++l) {
    for (int k : model.LinkSupport(l)) {
      const int b = block_of_link[model.dof(k).link];
      if (support_blocks[l].empty() || support_blocks[l].back() != b) {
        support_blocks[l].push_back(b);
      }
    }
  }
  return support_blocks;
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

}  // namespace mc::smooth_internal
