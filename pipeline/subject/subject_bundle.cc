#include "pipeline/subject/subject_bundle.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <memory>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/parallel.h"

namespace mc {
namespace {

using RowMajor3X = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;

// The parameter blocks Ceres works on, in one buffer in frame, marker, scale
// order. Ceres orders the blocks of an elimination group by address (a
// std::set of pointers) and adds up the Schur complement in that order: with
// each pose its own heap allocation the last digits of a calibration depended
// on the heap's layout (the length of argv[0] changed them).
class BundleBlocks {
 public:
  BundleBlocks(const SubjectBundleState& state, int num_dof)
      : num_frames_(static_cast<int>(state.poses.size())),
        num_markers_(static_cast<int>(state.offsets.size())),
        num_dof_(num_dof),
        values_(static_cast<size_t>(num_frames_) * num_dof + 3 * state.offsets.size() +
                state.scales.size()) {
    for (int f = 0; f < num_frames_; ++f) {
      Eigen::Map<Eigen::VectorXd>(pose(f), num_dof_) = state.poses[f];
    }
    for (int m = 0; m < num_markers_; ++m)
      Eigen::Map<Eigen::Vector3d>(offset(m)) = state.offsets[m];
    std::copy(state.scales.begin(), state.scales.end(), scale(0));
  }

  double* pose(int f) { return values_.data() + static_cast<size_t>(f) * num_dof_; }
  double* offset(int m) { return pose(num_frames_) + 3 * m; }
  double* scale(int s) { return offset(num_markers_) + s; }

  // Writes the current values into `state` (same sizes: no allocation).
  void CopyTo(SubjectBundleState* state) const {
    const double* v = values_.data();
    for (int f = 0; f < num_frames_; ++f, v += num_dof_) {
      state->poses[f] = Eigen::Map<const Eigen::VectorXd>(v, num_dof_);
    }
    for (int m = 0; m < num_markers_; ++m, v += 3) {
      state->offsets[m] = Eigen::Map<const Eigen::Vector3d>(v);
    }
    std::copy(v, v + state->scales.size(), state->scales.begin());
  }

 private:
  int num_frames_, num_markers_, num_dof_;
  std::vector<double> values_;
};

// Forward kinematics of every frame at the current evaluation point, shared
// by all marker costs of that point.
class FrameKinematics : public ceres::EvaluationCallback {
 public:
  FrameKinematics(const SubjectBundleProblem& problem, const BundleBlocks* blocks,
                  SubjectBundleState* state, int threads)
      : problem_(problem),
        blocks_(blocks),
        state_(state),
        threads_(threads),
        model_(*problem.base) {
    data_.reserve(problem.targets.size());
    for (size_t f = 0; f < problem.targets.size(); ++f) data_.emplace_back(model_);
  }

  void PrepareForEvaluation(bool /*evaluate_jacobians*/, bool new_evaluation_point) override {
    if (new_evaluation_point || !ready_) Update();
  }

  void Update() {
    blocks_->CopyTo(state_);
    ApplySegmentScales(*problem_.base, *problem_.segments, state_->scales, &model_);
    for (int m = 0; m < model_.num_markers(); ++m) {
      model_.mutable_marker(m).marker_in_link = state_->offsets[m];
    }
    ParallelFor(0, static_cast<int64_t>(data_.size()), threads_,
                [&](int64_t f, int) { ForwardKinematics(model_, state_->poses[f], &data_[f]); });
    ready_ = true;
  }

  const Model& model() const { return model_; }
  const KinematicsData& data(int frame) const { return data_[frame]; }

 private:
  const SubjectBundleProblem& problem_;
  const BundleBlocks* blocks_;
  SubjectBundleState* state_;  // the blocks' values, as the kinematics reads them
  int threads_;
  Model model_;
  std::vector<KinematicsData> data_;
  bool ready_ = false;
};

// The scales on a link's chain to the root (its own joint's included), each
// once, with the links of the chain it scales.
struct ChainScale {
  int scale = -1;
  std::vector<int> links;
};
std::vector<ChainScale> ChainScales(const Model& base, const SegmentScales& segments, int link) {
  std::vector<ChainScale> out;
  for (int l = link; l > 0; l = base.link(l).parent) {
    const int s = segments.link_scale[l];
    if (s < 0) continue;
    auto it =
        std::find_if(out.begin(), out.end(), [&](const ChainScale& c) { return c.scale == s; });
    if (it == out.end()) {
      out.push_back({s, {l}});
    } else {
      it->links.push_back(l);
    }
  }
  return out;
}

// One marker in one frame: parameter blocks q_f, offset_m, then the scales
// of its chain.
class MarkerCost : public ceres::CostFunction {
 public:
  MarkerCost(const FrameKinematics* kinematics, const Model& base, int frame, int marker,
             const Eigen::Vector3d& target, double inverse_sigma, std::vector<ChainScale> chain)
      : kinematics_(kinematics),
        base_(base),
        frame_(frame),
        marker_(marker),
        target_(target),
        inverse_sigma_(inverse_sigma),
        chain_(std::move(chain)) {
    set_num_residuals(3);
    mutable_parameter_block_sizes()->push_back(base.num_dof());
    mutable_parameter_block_sizes()->push_back(3);
    for (size_t k = 0; k < chain_.size(); ++k) mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* /*parameters*/, double* residuals,
                double** jacobians) const override {
    const KinematicsData& data = kinematics_->data(frame_);
    const Model& model = kinematics_->model();
    const Eigen::Vector3d& point = data.marker_in_world[marker_];
    Eigen::Map<Eigen::Vector3d> residual(residuals);
    residual = (point - target_) * inverse_sigma_;
    if (jacobians == nullptr) return true;
    const int link = base_.marker(marker_).link;
    if (jacobians[0] != nullptr) {
      Eigen::Map<RowMajor3X> jq(jacobians[0], 3, base_.num_dof());
      jq.setZero();
      const std::vector<int>& support = base_.LinkSupport(link);
      thread_local Jacobian3X compact;
      compact.resize(3, static_cast<int>(support.size()));
      PointJacobianCompact(model, data, link, point, compact);
      for (size_t a = 0; a < support.size(); ++a) {
        jq.col(support[a]) = compact.col(a) * inverse_sigma_;
      }
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> j_offset(jacobians[1]);
      j_offset = data.world_from_link_rotation[link] * inverse_sigma_;
    }
    for (size_t k = 0; k < chain_.size(); ++k) {
      if (jacobians[2 + k] == nullptr) continue;
      Eigen::Vector3d column = Eigen::Vector3d::Zero();
      for (int c : chain_[k].links) {
        column += data.world_from_link_rotation[base_.link(c).parent] *
                  base_.link(c).parent_from_joint.translation;
      }
      Eigen::Map<Eigen::Vector3d> j_scale(jacobians[2 + k]);
      j_scale = column * inverse_sigma_;
    }
    return true;
  }

 private:
  const FrameKinematics* kinematics_;
  const Model& base_;
  int frame_, marker_;
  Eigen::Vector3d target_;
  double inverse_sigma_;
  std::vector<ChainScale> chain_;
};

// |q (-) prior| / sigma per coordinate; the Jacobian (in tangent
// increments) is taken as the identity: exact for scalar coordinates, and
// within |x|^2 / 12 for rotations, for a term that only regularises.
class PoseCost : public ceres::CostFunction {
 public:
  PoseCost(const Model& base, const Eigen::VectorXd& prior, double inverse_sigma)
      : base_(base), prior_(prior), inverse_sigma_(inverse_sigma) {
    set_num_residuals(base.num_dof());
    mutable_parameter_block_sizes()->push_back(base.num_dof());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int n = base_.num_dof();
    const Eigen::Map<const Eigen::VectorXd> q(parameters[0], n);
    Eigen::Map<Eigen::VectorXd> r(residuals, n);
    Difference(base_, prior_, q, r);
    r *= inverse_sigma_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::MatrixXd> j(jacobians[0], n, n);
      j = Eigen::MatrixXd::Identity(n, n) * inverse_sigma_;
    }
    return true;
  }

 private:
  const Model& base_;
  Eigen::VectorXd prior_;
  double inverse_sigma_;
};

// The joint limits as a soft bound on each limited coordinate of a pose:
// (q - upper) / sigma above, (q - lower) / sigma below, 0 between. Without
// it the fitted poses leave the limits wherever that fits the markers
// better, and the calibrated markers sit where only such poses reach them:
// the IK and the labeler, which keep the limits, then miss them (the dev
// set's drop jumps: straight arms fitted with the elbows 10-20 degrees past
// their -5 degree limit, 40-50 mm RMS on the arm markers in every standing
// frame). The Jacobian is taken as the identity in tangent increments, as
// PoseCost's: exact for scalar coordinates, near it for limited rotation
// vectors, and the step is judged by the true cost.
class LimitCost : public ceres::CostFunction {
 public:
  LimitCost(const Model& base, std::vector<int> limited, double inverse_sigma)
      : base_(base), limited_(std::move(limited)), inverse_sigma_(inverse_sigma) {
    set_num_residuals(static_cast<int>(limited_.size()));
    mutable_parameter_block_sizes()->push_back(base.num_dof());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int n = base_.num_dof(), k = static_cast<int>(limited_.size());
    if (jacobians != nullptr && jacobians[0] != nullptr)
      std::fill(jacobians[0], jacobians[0] + k * n, 0.0);
    for (int i = 0; i < k; ++i) {
      const Dof& dof = base_.dof(limited_[i]);
      const double q = parameters[0][limited_[i]];
      const double excess = q > dof.upper ? q - dof.upper : q < dof.lower ? q - dof.lower : 0.0;
      residuals[i] = excess * inverse_sigma_;
      if (jacobians != nullptr && jacobians[0] != nullptr && excess != 0)
        jacobians[0][i * n + limited_[i]] = inverse_sigma_;
    }
    return true;
  }

 private:
  const Model& base_;
  std::vector<int> limited_;
  double inverse_sigma_;
};

// (x - prior) / sigma on a block of `size` values.
class VectorPrior : public ceres::CostFunction {
 public:
  VectorPrior(const double* prior, int size, double inverse_sigma)
      : prior_(prior, prior + size), inverse_sigma_(inverse_sigma) {
    set_num_residuals(size);
    mutable_parameter_block_sizes()->push_back(size);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int n = static_cast<int>(prior_.size());
    for (int i = 0; i < n; ++i) residuals[i] = (parameters[0][i] - prior_[i]) * inverse_sigma_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      std::fill(jacobians[0], jacobians[0] + n * n, 0.0);
      for (int i = 0; i < n; ++i) jacobians[0][i * n + i] = inverse_sigma_;
    }
    return true;
  }

 private:
  std::vector<double> prior_;
  double inverse_sigma_;
};

// Poses move in the tangent space; the costs' pose Jacobians are already
// with respect to the tangent increment (see the header).
class PoseManifold : public ceres::Manifold {
 public:
  explicit PoseManifold(const Model& base) : base_(base) {}
  int AmbientSize() const override { return base_.num_dof(); }
  int TangentSize() const override { return base_.num_dof(); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const int n = base_.num_dof();
    Eigen::Map<Eigen::VectorXd> out(x_plus_delta, n);
    Integrate(base_, Eigen::Map<const Eigen::VectorXd>(x, n),
              Eigen::Map<const Eigen::VectorXd>(delta, n), out);
    return out.allFinite();
  }
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {
    const int n = base_.num_dof();
    Eigen::Map<Eigen::MatrixXd> j(jacobian, n, n);
    j.setIdentity();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const int n = base_.num_dof();
    Eigen::Map<Eigen::VectorXd> out(y_minus_x, n);
    Difference(base_, Eigen::Map<const Eigen::VectorXd>(x, n),
               Eigen::Map<const Eigen::VectorXd>(y, n), out);
    return true;
  }
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {
    const int n = base_.num_dof();
    Eigen::Map<Eigen::MatrixXd> j(jacobian, n, n);
    j.setIdentity();
    return true;
  }

 private:
  const Model& base_;
};

// The poses' coordinates some marker term moves (the union of the used
// markers' link supports), ascending; all of them when every one is.
// Coordinates no marker moves (a BVH's fingers and toes beyond the last
// marker) are held by their prior alone, so every step leaves them at their
// start: the solve is the same without them, and Ceres' Schur elimination,
// quadratic in the pose block's tangent size, is cheaper (CMU's 96-DOF
// skeleton: 18 of them).
std::vector<int> MovedCoordinates(const SubjectBundleProblem& problem);

// A pose stepped only in `moved` of its coordinates (the others kept):
// Plus is Integrate with the other increments zero, so a step is the one
// the full tangent space would take when those increments are zero.
class MovedPoseManifold : public ceres::Manifold {
 public:
  MovedPoseManifold(const Model& base, std::vector<int> moved)
      : base_(base), moved_(std::move(moved)) {}
  int AmbientSize() const override { return base_.num_dof(); }
  int TangentSize() const override { return static_cast<int>(moved_.size()); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const int n = base_.num_dof();
    thread_local Eigen::VectorXd full;
    full.setZero(n);
    for (size_t i = 0; i < moved_.size(); ++i) full[moved_[i]] = delta[i];
    Eigen::Map<Eigen::VectorXd> out(x_plus_delta, n);
    Integrate(base_, Eigen::Map<const Eigen::VectorXd>(x, n), full, out);
    return out.allFinite();
  }
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {
    const int n = base_.num_dof(), k = TangentSize();
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> j(jacobian,
                                                                                         n, k);
    j.setZero();
    for (int i = 0; i < k; ++i) j(moved_[i], i) = 1;
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const int n = base_.num_dof();
    thread_local Eigen::VectorXd full;
    full.resize(n);
    Difference(base_, Eigen::Map<const Eigen::VectorXd>(x, n),
               Eigen::Map<const Eigen::VectorXd>(y, n), full);
    for (size_t i = 0; i < moved_.size(); ++i) y_minus_x[i] = full[moved_[i]];
    return true;
  }
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {
    const int n = base_.num_dof(), k = TangentSize();
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> j(jacobian,
                                                                                         k, n);
    j.setZero();
    for (int i = 0; i < k; ++i) j(i, moved_[i]) = 1;
    return true;
  }

 private:
  const Model& base_;
  std::vector<int> moved_;
};

bool UsesMarker(const SubjectBundleProblem& problem, int frame, int m) {
  return problem.base->marker(m).weight > 0 && problem.targets[frame].row(m).allFinite();
}

std::vector<int> MovedCoordinates(const SubjectBundleProblem& problem) {
  const Model& base = *problem.base;
  std::vector<char> moved(base.num_dof(), 0);
  for (size_t f = 0; f < problem.targets.size(); ++f) {
    for (int m = 0; m < base.num_markers(); ++m) {
      if (!UsesMarker(problem, static_cast<int>(f), m)) continue;
      for (int d : base.LinkSupport(base.marker(m).link)) moved[d] = 1;
    }
  }
  std::vector<int> out;
  for (int d = 0; d < base.num_dof(); ++d)
    if (moved[d]) out.push_back(d);
  return out;
}

// The Ceres problem of a bundle over its own copy of the values (the
// blocks), shared by the solve and the evaluation.
class BundleCeresProblem {
 public:
  BundleCeresProblem(const SubjectBundleProblem& problem, const SubjectBundleOptions& options,
                     SubjectBundleState* state)
      : blocks_(*state, problem.base->num_dof()),
        kinematics_(problem, &blocks_, state, std::max(1, options.threads)),
        ordering_(std::make_shared<ceres::ParameterBlockOrdering>()),
        ceres_problem_(ProblemOptions(&kinematics_)) {
    const Model& base = *problem.base;
    const int num_frames = static_cast<int>(problem.targets.size());
    MC_CHECK(static_cast<int>(state->poses.size()) == num_frames &&
             static_cast<int>(state->offsets.size()) == base.num_markers() &&
             static_cast<int>(state->scales.size()) == problem.segments->num_scales())
        << "the bundle state does not fit the problem";
    ceres::LossFunction* loss = new ceres::CauchyLoss(options.robust_scale);
    moved_ = MovedCoordinates(problem);
    if (moved_.empty()) {  // no marker term: the full tangent, as it stays
      for (int d = 0; d < base.num_dof(); ++d) moved_.push_back(d);
    }
    ceres::Manifold* manifold = static_cast<int>(moved_.size()) == base.num_dof()
                                    ? static_cast<ceres::Manifold*>(new PoseManifold(base))
                                    : new MovedPoseManifold(base, moved_);
    MC_LOG(kDebug) << "bundle: " << moved_.size() << " of " << base.num_dof()
                   << " pose coordinates moved by markers";

    std::vector<std::vector<ChainScale>> chains(base.num_markers());
    std::vector<char> marker_used(base.num_markers(), 0);
    std::vector<char> scale_used(problem.segments->num_scales(), 0);
    for (int m = 0; m < base.num_markers(); ++m) {
      chains[m] = ChainScales(base, *problem.segments, base.marker(m).link);
    }
    const double inverse_sigma = 1.0 / options.marker_sigma_m;
    std::vector<int> limited;  // the coordinates with a finite joint limit
    for (int d = 0; d < base.num_dof(); ++d) {
      if (std::isfinite(base.dof(d).lower) || std::isfinite(base.dof(d).upper))
        limited.push_back(d);
    }
    for (int f = 0; f < num_frames; ++f) {
      double* q = blocks_.pose(f);
      ceres_problem_.AddParameterBlock(q, base.num_dof(), manifold);
      ordering_->AddElementToGroup(q, 0);
      for (int m = 0; m < base.num_markers(); ++m) {
        if (!UsesMarker(problem, f, m)) continue;
        std::vector<double*> marker_blocks = {q, blocks_.offset(m)};
        for (const ChainScale& c : chains[m]) {
          marker_blocks.push_back(blocks_.scale(c.scale));
          scale_used[c.scale] = 1;
        }
        marker_used[m] = 1;
        const double weight = std::sqrt(base.marker(m).weight);
        marker_residuals_.push_back(ceres_problem_.AddResidualBlock(
            new MarkerCost(&kinematics_, base, f, m, problem.targets[f].row(m).transpose(),
                           inverse_sigma * weight, chains[m]),
            loss, marker_blocks));
      }
      ceres_problem_.AddResidualBlock(
          new PoseCost(base, problem.pose_priors[f], 1.0 / options.pose_prior_sigma), nullptr, q);
      if (options.limit_sigma > 0 && !limited.empty()) {
        ceres_problem_.AddResidualBlock(new LimitCost(base, limited, 1.0 / options.limit_sigma),
                                        nullptr, q);
      }
    }
    for (int m = 0; m < base.num_markers(); ++m) {
      if (!marker_used[m]) continue;
      ordering_->AddElementToGroup(blocks_.offset(m), 1);
      ceres_problem_.AddResidualBlock(new VectorPrior(problem.offset_priors[m].data(), 3,
                                                      1.0 / problem.offset_prior_sigma_m[m]),
                                      nullptr, blocks_.offset(m));
    }
    const double one = 1.0;
    for (int s = 0; s < problem.segments->num_scales(); ++s) {
      if (!scale_used[s]) continue;
      ordering_->AddElementToGroup(blocks_.scale(s), 1);
      ceres_problem_.AddResidualBlock(new VectorPrior(&one, 1, 1.0 / options.scale_prior_sigma),
                                      nullptr, blocks_.scale(s));
    }
  }
  BundleCeresProblem(const BundleCeresProblem&) = delete;
  BundleCeresProblem& operator=(const BundleCeresProblem&) = delete;

  BundleBlocks& blocks() { return blocks_; }
  ceres::Problem& ceres_problem() { return ceres_problem_; }
  const std::shared_ptr<ceres::ParameterBlockOrdering>& ordering() const { return ordering_; }
  // The marker terms, in frame then marker order.
  const std::vector<ceres::ResidualBlockId>& marker_residuals() const { return marker_residuals_; }
  // The pose coordinates stepped (the pose blocks' tangent), ascending.
  const std::vector<int>& moved() const { return moved_; }

 private:
  static ceres::Problem::Options ProblemOptions(ceres::EvaluationCallback* callback) {
    ceres::Problem::Options options;
    options.evaluation_callback = callback;
    return options;
  }

  BundleBlocks blocks_;
  FrameKinematics kinematics_;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering_;
  ceres::Problem ceres_problem_;
  std::vector<ceres::ResidualBlockId> marker_residuals_;
  std::vector<int> moved_;
};

}  // namespace

Model CalibratedModel(const Model& base, const SegmentScales& segments,
                      const SubjectBundleState& state) {
  Model model = base;
  ApplySegmentScales(base, segments, state.scales, &model);
  for (int m = 0; m < model.num_markers(); ++m) {
    model.mutable_marker(m).marker_in_link = state.offsets[m];
  }
  return model;
}

Eigen::Matrix<double, 3, Eigen::Dynamic> MarkerScaleJacobian(const Model& base,
                                                             const SegmentScales& segments,
                                                             const KinematicsData& data,
                                                             int marker) {
  Eigen::Matrix<double, 3, Eigen::Dynamic> j =
      Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, segments.num_scales());
  for (int l = base.marker(marker).link; l > 0; l = base.link(l).parent) {
    const int s = segments.link_scale[l];
    if (s < 0) continue;
    j.col(s) += data.world_from_link_rotation[base.link(l).parent] *
                base.link(l).parent_from_joint.translation;
  }
  return j;
}

SubjectBundleSummary SolveSubjectBundle(const SubjectBundleProblem& problem,
                                        const SubjectBundleOptions& options,
                                        SubjectBundleState* state) {
  BundleCeresProblem bundle(problem, options, state);
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.linear_solver_ordering = bundle.ordering();
  solver_options.max_num_iterations = options.max_iterations;
  // One thread: the solution must not depend on how reductions were split.
  solver_options.num_threads = 1;
  solver_options.function_tolerance = 1e-10;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-10;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &bundle.ceres_problem(), &ceres_summary);
  bundle.blocks().CopyTo(state);

  SubjectBundleSummary summary;
  summary.iterations = static_cast<int>(ceres_summary.iterations.size());
  summary.initial_cost = ceres_summary.initial_cost;
  summary.final_cost = ceres_summary.final_cost;
  summary.usable = ceres_summary.IsSolutionUsable();
  summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
  summary.message = ceres_summary.BriefReport();
  return summary;
}

SubjectBundleEvaluation EvaluateSubjectBundleMarkers(const SubjectBundleProblem& problem,
                                                     const SubjectBundleOptions& options,
                                                     const SubjectBundleState& state) {
  SubjectBundleState values = state;
  BundleCeresProblem bundle(problem, options, &values);
  const Model& base = *problem.base;
  const int num_frames = static_cast<int>(problem.targets.size());
  const int num_dof = base.num_dof();
  // The columns in the layout the header names; a block no marker term uses
  // is not in the problem and keeps zero columns.
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.residual_blocks = bundle.marker_residuals();
  evaluate.apply_loss_function = false;
  std::vector<int> first_column;
  std::vector<char> is_pose;
  auto add_block = [&](double* block, int column, bool pose) {
    if (!bundle.ceres_problem().HasParameterBlock(block)) return;
    evaluate.parameter_blocks.push_back(block);
    first_column.push_back(column);
    is_pose.push_back(pose);
  };
  for (int f = 0; f < num_frames; ++f) add_block(bundle.blocks().pose(f), f * num_dof, true);
  const int offsets_column = num_frames * num_dof;
  for (int m = 0; m < base.num_markers(); ++m) {
    add_block(bundle.blocks().offset(m), offsets_column + 3 * m, false);
  }
  const int scales_column = offsets_column + 3 * base.num_markers();
  for (int s = 0; s < problem.segments->num_scales(); ++s) {
    add_block(bundle.blocks().scale(s), scales_column + s, false);
  }
  std::vector<double> residuals;
  ceres::CRSMatrix jacobian;
  bundle.ceres_problem().Evaluate(evaluate, nullptr, &residuals, nullptr, &jacobian);

  // Ceres numbers the columns by the blocks' order in parameter_blocks.
  std::vector<int> column_of(jacobian.num_cols);
  for (size_t b = 0, ceres_column = 0; b < evaluate.parameter_blocks.size(); ++b) {
    const int size = bundle.ceres_problem().ParameterBlockTangentSize(evaluate.parameter_blocks[b]);
    // A pose's tangent is its moved coordinates (the others' columns zero).
    for (int k = 0; k < size; ++k)
      column_of[ceres_column++] = first_column[b] + (is_pose[b] ? bundle.moved()[k] : k);
  }
  SubjectBundleEvaluation out;
  out.residuals = Eigen::Map<const Eigen::VectorXd>(residuals.data(),
                                                    static_cast<Eigen::Index>(residuals.size()));
  out.jacobian =
      Eigen::MatrixXd::Zero(jacobian.num_rows, scales_column + problem.segments->num_scales());
  for (int r = 0; r < jacobian.num_rows; ++r) {
    for (int i = jacobian.rows[r]; i < jacobian.rows[r + 1]; ++i) {
      out.jacobian(r, column_of[jacobian.cols[i]]) = jacobian.values[i];
    }
  }
  return out;
}

SubjectUncertainty EstimateSubjectUncertainty(const SubjectBundleProblem& problem,
                                              const SubjectBundleOptions& options,
                                              const SubjectBundleState& state) {
  const Model& base = *problem.base;
  const SegmentScales& segments = *problem.segments;
  const int num_scales = segments.num_scales();
  const int num_globals = num_scales + 3 * base.num_markers();
  const int n = base.num_dof();
  const Model model = CalibratedModel(base, segments, state);
  const double inverse_sigma = 1.0 / options.marker_sigma_m;
  const int threads = std::max(1, options.threads);
  std::vector<Eigen::MatrixXd> partial(threads, Eigen::MatrixXd::Zero(num_globals, num_globals));
  std::vector<std::unique_ptr<KinematicsData>> data(threads);
  ParallelFor(0, static_cast<int64_t>(problem.targets.size()), threads, [&](int64_t f, int worker) {
    if (!data[worker]) data[worker] = std::make_unique<KinematicsData>(model);
    KinematicsData& d = *data[worker];
    ForwardKinematics(model, state.poses[f], &d);
    std::vector<int> used;
    for (int m = 0; m < base.num_markers(); ++m) {
      if (UsesMarker(problem, static_cast<int>(f), m)) used.push_back(m);
    }
    const int rows = 3 * static_cast<int>(used.size());
    Eigen::MatrixXd jq = Eigen::MatrixXd::Zero(rows, n);
    Eigen::MatrixXd jg = Eigen::MatrixXd::Zero(rows, num_globals);
    Jacobian3X compact;
    for (size_t i = 0; i < used.size(); ++i) {
      const int m = used[i];
      const int link = base.marker(m).link;
      const double w = inverse_sigma * std::sqrt(base.marker(m).weight);
      const std::vector<int>& support = base.LinkSupport(link);
      compact.resize(3, static_cast<int>(support.size()));
      PointJacobianCompact(model, d, link, d.marker_in_world[m], compact);
      for (size_t a = 0; a < support.size(); ++a)
        jq.block<3, 1>(3 * i, support[a]) = compact.col(a) * w;
      jg.block(3 * i, 0, 3, num_scales) = MarkerScaleJacobian(base, segments, d, m) * w;
      jg.block<3, 3>(3 * i, num_scales + 3 * m) = d.world_from_link_rotation[link] * w;
    }
    Eigen::MatrixXd a = jq.transpose() * jq;
    // Poses free: what the pose prior alone would hold is not determined by
    // the data (a tiny weight only keeps DOF no marker sees invertible).
    a.diagonal().array() += 1e-9 * (1.0 + a.diagonal().array());
    const Eigen::MatrixXd b = jq.transpose() * jg;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
    partial[worker].noalias() += jg.transpose() * jg - b.transpose() * ldlt.solve(b);
  });
  Eigen::MatrixXd information = Eigen::MatrixXd::Zero(num_globals, num_globals);
  for (const Eigen::MatrixXd& p : partial) information += p;
  for (int s = 0; s < num_scales; ++s) {
    information(s, s) += 1.0 / (options.scale_prior_sigma * options.scale_prior_sigma);
  }
  for (int m = 0; m < base.num_markers(); ++m) {
    const double sigma = problem.offset_prior_sigma_m[m];
    for (int k = 0; k < 3; ++k)
      information(num_scales + 3 * m + k, num_scales + 3 * m + k) += 1.0 / (sigma * sigma);
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(information);
  const Eigen::MatrixXd covariance =
      ldlt.solve(Eigen::MatrixXd::Identity(num_globals, num_globals));
  SubjectUncertainty result;
  for (int s = 0; s < num_scales; ++s)
    result.scale_sigma.push_back(std::sqrt(std::max(0.0, covariance(s, s))));
  for (int m = 0; m < base.num_markers(); ++m) {
    Eigen::Vector3d sigma;
    for (int k = 0; k < 3; ++k) {
      const int i = num_scales + 3 * m + k;
      sigma[k] = std::sqrt(std::max(0.0, covariance(i, i)));
    }
    result.offset_sigma_m.push_back(sigma);
  }
  return result;
}

}  // namespace mc
