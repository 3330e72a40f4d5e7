#include "tools/mc-solve/solve.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "core/geometry/rigid_fit.h"
#include "core/geometry/rotation.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "core/util/parallel.h"
#include "core/util/statistics.h"
#include "formats/opensim/any_model.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/stage_provenance.h"
#include "formats/subject/model_file.h"
#include "tools/mc-solve/ik_setup_apply.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMedianWindow = 15;  // frames of the running residual median
constexpr int kMinMedianFrames = 3;
constexpr int kSolveRounds = 3;
constexpr double kRestartPriorWeight =
    1e-3;  // the first stage of a restart  // solves of max_iterations each before giving up

// Splits "NAME=W"; throws UsageError otherwise.
void ParseMarkerWeight(const std::string& text, std::string* name, double* weight) {
  const size_t eq = text.rfind('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw UsageError("--marker-weight " + text + ": expected NAME=WEIGHT, e.g. LASI=2");
  }
  *name = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  char* end = nullptr;
  *weight = std::strtod(value.c_str(), &end);
  if (end != value.c_str() + value.size() || !std::isfinite(*weight) || *weight < 0) {
    throw UsageError("--marker-weight " + text + ": the weight must be a finite number >= 0");
  }
}

// The root of an OpenSim model (formats/opensim): three sliders, then three
// hinges about distinct coordinate axes (+x, +y, +z in some order), each
// joint frame at the previous link's origin, unrotated: OpenSim's
// ground_pelvis CustomJoint. The sixth link is the pelvis.
bool IsChainRoot(const Model& model, EulerOrder* order) {
  if (model.num_links() < 6) return false;
  int axes[3];
  for (int l = 0; l < 6; ++l) {
    const Link& link = model.link(l);
    const JointType type = l < 3 ? JointType::kSlider : JointType::kHinge;
    if (link.parent != l - 1 || link.joint.type != type || link.joint.coupled()) return false;
    if (l > 0 && (!link.parent_from_joint.translation.isZero(0) ||
                  link.parent_from_joint.rotation.vec() != Eigen::Vector3d::Zero())) {
      return false;
    }
    if (l >= 3) {
      Eigen::Index axis;
      if (link.joint.axis.maxCoeff(&axis) != 1.0) return false;  // +x, +y or +z exactly
      axes[l - 3] = static_cast<int>(axis);
    }
  }
  Eigen::Matrix3d sliders;
  for (int l = 0; l < 3; ++l) sliders.col(l) = model.link(l).joint.axis;
  if (std::abs(sliders.determinant()) < 1e-6) return false;
  for (EulerOrder candidate : {EulerOrder::kXYZ, EulerOrder::kXZY, EulerOrder::kYXZ,
                               EulerOrder::kYZX, EulerOrder::kZXY, EulerOrder::kZYX}) {
    if (EulerAxis(candidate, 0) == axes[0] && EulerAxis(candidate, 1) == axes[1] &&
        EulerAxis(candidate, 2) == axes[2]) {
      *order = candidate;
      return true;
    }
  }
  return false;  // an axis repeats
}

// Places the model's default pose on the measured markers: the rigid motion
// (Kabsch) that best carries the default-pose markers of the root and its
// children onto their measurements (all present markers when those are fewer
// than 3) moves the root. The root is a free joint, or OpenSim's chain of
// three sliders and three hinges (IsChainRoot); otherwise nothing is placed.
class RigidPlacer {
 public:
  explicit RigidPlacer(const Model& model) : default_pose_(model.DefaultPose()) {
    KinematicsData data(model);
    ForwardKinematics(model, default_pose_, &data);
    root_free_ = model.num_links() > 0 && model.link(0).joint.type == JointType::kFree;
    chain_root_ = !root_free_ && IsChainRoot(model, &chain_order_);
    root_link_ = chain_root_ ? 5 : 0;
    default_markers_ = data.marker_in_world;
    if (root_free_ || chain_root_) {
      world_from_root_ =
          Rigid3d(data.world_from_link_rotation[root_link_], data.link_origin_in_world[root_link_]);
      joint_from_parent_ = model.link(0).parent_from_joint.Inverse();
    }
    if (chain_root_) {
      for (int l = 0; l < 3; ++l) chain_sliders_.col(l) = model.link(l).joint.axis;
    }
    for (int m = 0; m < model.num_markers(); ++m) {
      const int link = model.marker(m).link;
      (link == root_link_ || model.link(link).parent == root_link_ ? root_markers_ : other_markers_)
          .push_back(m);
    }
  }

  // *q = the default pose with the root placed on `targets`.
  void Place(const MarkerPositions& targets, Eigen::VectorXd* q) const {
    *q = default_pose_;
    if (!root_free_ && !chain_root_) return;
    Eigen::Matrix3d rotation;
    Eigen::Vector3d translation;
    if (!Fit(targets, root_markers_, nullptr, &rotation, &translation) &&
        !Fit(targets, root_markers_, &other_markers_, &rotation, &translation)) {
      return;
    }
    // world_from_root' = motion * world_from_root = parent_from_joint * T(q).
    const Rigid3d motion(rotation, translation);
    const Rigid3d joint_motion = joint_from_parent_ * motion * world_from_root_;
    if (chain_root_) {
      // joint_motion = Trans(sum d_i slider_i) * R(order, angles).
      q->segment<3>(0) = chain_sliders_.lu().solve(joint_motion.translation);
      q->segment<3>(3) = MatrixToEulerNear(joint_motion.RotationMatrix(), chain_order_,
                                           default_pose_.segment<3>(3));
      return;
    }
    q->segment<3>(0) = joint_motion.translation;
    q->segment<3>(3) = RotationVectorNear(joint_motion.rotation, default_pose_.segment<3>(3));
  }

 private:
  // Kabsch over the present markers of `first` (and `second`); false when
  // fewer than 3 are present or they are collinear. Runs only on restarts.
  bool Fit(const MarkerPositions& targets, const std::vector<int>& first,
           const std::vector<int>* second, Eigen::Matrix3d* rotation,
           Eigen::Vector3d* translation) const {
    std::vector<Eigen::Vector3d> source, target;
    auto add = [&](const std::vector<int>& markers) {
      for (int m : markers) {
        if (!targets.row(m).allFinite()) continue;
        source.push_back(default_markers_[m]);
        target.push_back(targets.row(m).transpose());
      }
    };
    add(first);
    if (second != nullptr) add(*second);
    const std::optional<RigidFit> fit = FitRigid(source, target);
    if (!fit) return false;
    *rotation = fit->rotation;
    *translation = fit->translation;
    return true;
  }

  Eigen::VectorXd default_pose_;
  bool root_free_ = false;
  bool chain_root_ = false;  // IsChainRoot
  EulerOrder chain_order_ = EulerOrder::kXYZ;
  Eigen::Matrix3d chain_sliders_ = Eigen::Matrix3d::Identity();
  int root_link_ = 0;  // the link the fit moves
  std::vector<Eigen::Vector3d> default_markers_;
  Rigid3d world_from_root_, joint_from_parent_;
  std::vector<int> root_markers_, other_markers_;
};

// One solve's outcome, kept until the better of two is chosen.
struct Candidate {
  explicit Candidate(const Model& model) : q(model.num_dof()), residual(model.num_markers()) {}
  Eigen::VectorXd q;
  Eigen::VectorXd residual;  // per model marker, NaN when missing
  MarkerIkSummary summary;
};

// Everything a worker needs, sized once.
struct Worker {
  explicit Worker(const Model& model)
      : workspace(model),
        targets(model.num_markers(), 3),
        first(model),
        second(model),
        held(model.num_dof()),
        prior(model.num_dof()) {}
  MarkerIkWorkspace workspace;
  MarkerPositions targets;
  Candidate first, second;
  Eigen::VectorXd held;   // the last pose, kept while a restart is tried
  Eigen::VectorXd prior;  // --ik-setup: the warm start with the coordinate tasks' values
  RunningMedian<kMedianWindow> recent_rms;  // of the frames since the last restart
};

struct Solver {
  const Model& model;
  const MarkerIkOptions& ik;
  const MarkerIkOptions& restart_ik;
  const SolveOptions& options;
  const RigidPlacer& placer;
  const LabelsData& labels;
  const std::vector<int>& column;  // model marker -> file column, -1 absent
  PoseData* pose;
  std::vector<int>* iterations;  // per frame
  const IkSetupPlan* plan;       // --ik-setup, else nullptr

  // SolveMarkerIk from *q with the prior at *q, or with --ik-setup at *q but
  // for the coordinate tasks' values.
  void SolveFrom(const MarkerIkOptions& options, Worker* worker, Candidate* candidate) const {
    if (plan == nullptr) {
      SolveMarkerIk(model, options, worker->targets, &candidate->q, &worker->workspace,
                    &candidate->summary);
      return;
    }
    worker->prior = candidate->q;
    for (int d = 0; d < model.num_dof(); ++d) {
      if (plan->has_task[d]) worker->prior[d] = plan->task_value[d];
    }
    SolveMarkerIk(model, options, worker->targets, worker->prior, &candidate->q, &worker->workspace,
                  &candidate->summary);
  }

  // Solves from candidate->q (warm start and prior) and records residuals.
  void Solve(Worker* worker, Candidate* candidate) const {
    SolveFrom(ik, worker, candidate);
    const KinematicsData& fk = worker->workspace.kinematics();
    for (int m = 0; m < model.num_markers(); ++m) {
      candidate->residual[m] =
          worker->targets.row(m).allFinite() && model.marker(m).weight > 0
              ? (fk.marker_in_world[m] - worker->targets.row(m).transpose()).norm()
              : kNaN;
    }
  }

  // A start far from the pose: the default pose placed rigidly on the
  // markers, then a first solve with a firm prior (towards that start), which
  // keeps the nearly singular chains of big models from wandering into a
  // distant minimum; the solve with the user's options follows.
  void Restart(Worker* worker, Candidate* candidate, int* iters) const {
    placer.Place(worker->targets, &candidate->q);
    SolveFrom(restart_ik, worker, candidate);
    *iters += candidate->summary.iterations;
  }

  void LoadTargets(int64_t frame, Worker* worker) const {
    for (int m = 0; m < model.num_markers(); ++m) {
      if (column[m] < 0) {
        worker->targets.row(m).setConstant(kNaN);
      } else {
        const double* p = &labels.position[3 * labels.Slot(frame, column[m])];
        worker->targets.row(m) << p[0], p[1], p[2];
      }
    }
  }

  // Solves frames [warm_begin, end) in order, keeps [begin, end).
  void SolveChunk(int64_t warm_begin, int64_t begin, int64_t end, Worker* worker) const {
    const int dof = model.num_dof();
    const int markers = model.num_markers();
    bool restart = true;  // next frame starts from the placed default pose
    bool have_pose = false;
    Eigen::VectorXd& q = worker->first.q;
    RunningMedian<kMedianWindow>& recent_rms = worker->recent_rms;
    recent_rms.Clear();
    for (int64_t t = warm_begin; t < end; ++t) {
      const bool keep = t >= begin;
      LoadTargets(t, worker);
      int iters = 0;
      if (restart) {
        if (have_pose) worker->held = q;
        Restart(worker, &worker->first, &iters);
      }
      Solve(worker, &worker->first);
      iters += worker->first.summary.iterations;
      // A solve that ran out of iterations (a restart far from the pose, a
      // crawl along a redundant chain) goes on from where it stopped.
      for (int round = 1;
           round < kSolveRounds && worker->first.summary.status == MarkerIkStatus::kMaxIterations;
           ++round) {
        Solve(worker, &worker->first);
        iters += worker->first.summary.iterations;
      }
      uint32_t status = 0;
      Candidate* best = &worker->first;
      const MarkerIkStatus first_status = worker->first.summary.status;
      if (first_status == MarkerIkStatus::kTooFewMarkers) {
        // The previous frame's pose is held (SolveMarkerIk left q as it was;
        // after a restart it is the copy kept before placing).
        status = kPoseTooFewMarkers;
        if (!have_pose) status |= kPoseFailed;
        if (have_pose && restart) q = worker->held;
        restart = true;
        recent_rms.Clear();
      } else {
        const double median = recent_rms.size() >= kMinMedianFrames ? recent_rms.Median() : kNaN;
        auto jumped = [&](const Candidate& c) {
          const double rms = c.summary.rms_residual_m;
          return rms > options.flip_min_rms_m &&
                 (!(median > 0) || rms > options.flip_ratio * median);
        };
        const bool first_jumped = !restart && jumped(worker->first);
        if (first_jumped || (!restart && first_status == MarkerIkStatus::kMaxIterations)) {
          Restart(worker, &worker->second, &iters);
          Solve(worker, &worker->second);
          iters += worker->second.summary.iterations;
          // The marker fit decides (the costs' prior terms pull towards
          // different poses).
          if (worker->second.summary.IsSolutionUsable() &&
              worker->second.summary.rms_residual_m < worker->first.summary.rms_residual_m) {
            best = &worker->second;
            if (first_jumped) status |= kPoseRecoveredFlip;
          }
        }
        const MarkerIkStatus s = best->summary.status;
        if (s == MarkerIkStatus::kConverged) status |= kPoseConverged;
        if (s == MarkerIkStatus::kHitLimit) status |= kPoseConverged | kPoseHitLimit;
        if (s == MarkerIkStatus::kMaxIterations && jumped(*best)) {
          status |= kPoseFailed;
        }
        if (best != &worker->first) worker->first.q = best->q;
        restart = (status & kPoseFailed) != 0;
        have_pose = !restart;
        if (!restart) {
          recent_rms.Add(best->summary.rms_residual_m);
        } else {
          recent_rms.Clear();
        }
      }
      if (!keep) continue;
      (*iterations)[t] = iters;
      pose->status[t] = status;
      double* q_out = &pose->q[t * dof];
      float* residual_out = &pose->marker_residual_m[t * markers];
      const bool failed = (status & kPoseFailed) != 0;
      for (int i = 0; i < dof; ++i) q_out[i] = failed ? kNaN : q[i];
      const bool solved = first_status != MarkerIkStatus::kTooFewMarkers && !failed;
      for (int m = 0; m < markers; ++m) {
        residual_out[m] = solved ? static_cast<float>(best->residual[m]) : NAN;
      }
      pose->residual_rms_m[t] = solved ? static_cast<float>(best->summary.rms_residual_m) : NAN;
      pose->residual_max_m[t] = solved ? static_cast<float>(best->summary.max_residual_m) : NAN;
    }
  }
};

double Quantile(std::vector<int> values, double p) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const size_t at = std::min(values.size() - 1,
                             static_cast<size_t>(std::ceil(p * values.size())) - (p > 0 ? 1 : 0));
  return values[at];
}

// --smooth: refines the per-frame poses, then recomputes the residuals and
// the at-a-limit bit of the frames it moved.
void Smooth(const Model& model, const SolveOptions& options, const LabelsData& labels,
            const std::vector<int>& column, PoseData* pose, SolveSummary* summary) {
  const int64_t T = labels.num_frames;
  if (!(labels.trial.frame_rate_hz > 0)) {
    throw InputError(options.input_path, "frame_rate_hz",
                     "the frame rate is missing or not positive; --smooth needs frame times",
                     "solve without --smooth, or write the file with its frame rate");
  }
  std::vector<double> time_s(T);
  for (int64_t t = 0; t < T; ++t) {
    time_s[t] = static_cast<double>(labels.trial.frame_index[t]) / labels.trial.frame_rate_hz;
  }
  const int markers = model.num_markers();
  auto load = [&](int64_t frame, MarkerPositions* targets) {
    for (int m = 0; m < markers; ++m) {
      if (column[m] < 0) {
        targets->row(m).setConstant(kNaN);
      } else {
        const double* p = &labels.position[3 * labels.Slot(frame, column[m])];
        targets->row(m) << p[0], p[1], p[2];
      }
    }
  };
  SmoothOptions smooth = options.smooth_options;
  smooth.threads = options.threads;
  summary->smooth = SmoothPoses(model, smooth, time_s, load, &pose->q);
  summary->smoothed = true;

  const int dof = model.num_dof();
  const Eigen::VectorXd lower = model.LowerLimits(), upper = model.UpperLimits();
  KinematicsData fk(model);
  MarkerPositions targets(markers, 3);
  for (int64_t t = 0; t < T; ++t) {
    if (!std::isfinite(pose->residual_rms_m[t])) continue;  // no fit (too few markers, failed)
    const Eigen::Map<const Eigen::VectorXd> q(&pose->q[t * dof], dof);
    ForwardKinematics(model, q, &fk);
    load(t, &targets);
    double sum_squares = 0, max_residual = 0;
    int used = 0;
    for (int m = 0; m < markers; ++m) {
      float& out = pose->marker_residual_m[t * markers + m];
      if (!std::isfinite(out)) continue;
      const double r = (fk.marker_in_world[m] - targets.row(m).transpose()).norm();
      out = static_cast<float>(r);
      sum_squares += r * r;
      max_residual = std::max(max_residual, r);
      ++used;
    }
    if (used > 0) {
      pose->residual_rms_m[t] = static_cast<float>(std::sqrt(sum_squares / used));
      pose->residual_max_m[t] = static_cast<float>(max_residual);
    }
    bool at_limit = false;
    for (int i = 0; i < dof; ++i) {
      at_limit |= q[i] <= lower[i] + 1e-9 || q[i] >= upper[i] - 1e-9;
    }
    uint32_t& status = pose->status[t];
    if (status & kPoseConverged)
      status = at_limit ? status | kPoseHitLimit : status & ~kPoseHitLimit;
  }
}

}  // namespace

void SolveOptions::Validate() const {
  if (input_path.empty()) throw OptionsError("mc-solve: the input labels file is missing");
  if (output_path.empty()) throw OptionsError("mc-solve: -o OUTPUT.pose.h5 is missing");
  if (!(prior_weight >= 0) || !std::isfinite(prior_weight)) {
    throw OptionsError("--prior-weight must be a finite number >= 0");
  }
  if (max_iterations < 1) throw OptionsError("--max-iterations must be at least 1");
  if (!(flip_ratio >= 1) || !std::isfinite(flip_ratio)) {
    throw OptionsError("--flip-ratio must be a finite number >= 1");
  }
  if (!(flip_min_rms_m >= 0) || !std::isfinite(flip_min_rms_m)) {
    throw OptionsError("--flip-min-rms-mm must be a finite number >= 0");
  }
  if (threads < 1) throw OptionsError("--threads must be at least 1");
  if (smooth) smooth_options.Validate();
  std::string name;
  double weight = 0;
  for (const std::string& text : marker_weights) ParseMarkerWeight(text, &name, &weight);
}

std::string SolveSummary::Report() const {
  std::ostringstream out;
  out << "mc-solve: " << frames << " frames, " << num_dof << " DOF, " << num_markers_used
      << " markers; converged " << converged << " (at a limit " << hit_limit
      << "), stopped at max iterations " << max_iterations << ", too few markers "
      << too_few_markers << ", failed " << failed << ", recovered from a jump " << recovered
      << "\nmc-solve: iterations per frame median " << median_iterations << ", p99 "
      << p99_iterations << "; RMS residual " << rms_residual_m * 1e3 << " mm; "
      << (seconds > 0 ? frames / seconds : 0.0) << " frames/s";
  if (smoothed) {
    out << "\nmc-solve: --smooth: " << smooth.frames << " frames in " << smooth.windows
        << " windows (" << smooth.windows_not_converged << " stopped at the iteration limit), "
        << smooth.iterations << " iterations, cost " << smooth.initial_cost << " -> "
        << smooth.final_cost << " m^2; "
        << (smooth.seconds > 0 ? smooth.frames / smooth.seconds : 0.0) << " frames/s";
  }
  return out.str();
}

SolveSummary RunSolve(const SolveOptions& options) {
  options.Validate();
  LabelsData labels = ReadLabelsFile(options.input_path);
  IkSetup setup;
  if (!options.ik_setup_path.empty()) {
    setup = ReadIkSetupFile(options.ik_setup_path);
    SelectTimeRange(setup, options.ik_setup_path, &labels);
  }

  Model model;
  if (!options.model_path.empty()) {
    model = ReadAnyModelFile(options.model_path);
  } else if (!labels.trial.model_yaml.empty()) {
    model = ParseModelYaml(labels.trial.model_yaml, options.input_path + ": /model");
  } else {
    throw InputError(options.input_path, "/model", "the labels file carries no subject model",
                     "pass the model with --model subject.yaml");
  }
  const std::string& model_source =
      options.model_path.empty() ? options.input_path : options.model_path;
  IkSetupPlan plan;
  if (!options.ik_setup_path.empty()) {
    plan = ApplyIkSetup(setup, options.ik_setup_path, options.prior_weight, &model);
    for (const std::string& name : plan.markers_without_task) {
      MC_LOG(kInfo) << options.ik_setup_path << ": model marker '" << name
                    << "' has no marker task: not used";
    }
  }
  for (const std::string& text : options.marker_weights) {
    std::string name;
    double weight = 0;
    ParseMarkerWeight(text, &name, &weight);
    const int m = model.FindMarker(name);
    if (m < 0) {
      throw InputError(
          model_source, "markers",
          "--marker-weight names marker '" + name + "', which model '" + model.name + "' lacks",
          "use one of the model's marker names");
    }
    model.mutable_marker(m).weight = weight;
  }

  SolveSummary summary;
  summary.num_dof = model.num_dof();
  std::vector<int> column(model.num_markers(), -1);
  for (int c = 0; c < labels.num_markers(); ++c) {
    const int m = model.FindMarker(labels.marker_names[c]);
    if (m < 0) {
      summary.ignored_markers.push_back(labels.marker_names[c]);
    } else {
      column[m] = c;
    }
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    if (column[m] < 0)
      summary.absent_markers.push_back(model.marker(m).name);
    else
      ++summary.num_markers_used;
  }
  if (summary.num_markers_used < 3) {
    throw InputError(options.input_path, "/labels/marker_names",
                     "only " + std::to_string(summary.num_markers_used) + " of its " +
                         std::to_string(labels.num_markers()) + " markers are markers of model '" +
                         model.name + "' (" + model_source + "); at least 3 are needed",
                     "pass the model (or marker set) the markers were placed for with --model");
  }
  for (const std::string& name : summary.ignored_markers) {
    MC_LOG(kWarning) << options.input_path << ": marker '" << name << "' is not in model '"
                     << model.name << "': ignored";
  }
  for (const std::string& name : summary.absent_markers) {
    MC_LOG(kWarning) << options.input_path << ": model marker '" << name
                     << "' is not in the file: missing in every frame";
  }

  MarkerIkOptions ik;
  ik.prior_rotation_weight = options.prior_weight;
  ik.prior_translation_weight = options.prior_weight;
  ik.max_iterations = options.max_iterations;
  ik.dof_prior_weight = plan.dof_prior_weight;
  ik.Validate();
  MarkerIkOptions restart_ik = ik;
  restart_ik.prior_rotation_weight = std::max(ik.prior_rotation_weight, kRestartPriorWeight);
  restart_ik.prior_translation_weight = std::max(ik.prior_translation_weight, kRestartPriorWeight);
  for (double& weight : restart_ik.dof_prior_weight) {
    weight = std::max(weight, kRestartPriorWeight);
  }

  const int64_t T = labels.num_frames;
  const int dof = model.num_dof();
  const int markers = model.num_markers();
  PoseData pose;
  pose.trial = labels.trial;
  pose.trial.model_yaml = ModelToYaml(model);
  pose.num_frames = static_cast<int>(T);
  for (int i = 0; i < dof; ++i) pose.coordinate_names.push_back(model.dof(i).name);
  for (int m = 0; m < markers; ++m) pose.marker_names.push_back(model.marker(m).name);
  pose.q.assign(static_cast<size_t>(T) * dof, kNaN);
  pose.residual_rms_m.assign(T, NAN);
  pose.residual_max_m.assign(T, NAN);
  pose.marker_residual_m.assign(static_cast<size_t>(T) * markers, NAN);
  pose.status.assign(T, 0);
  std::vector<int> iterations(T, 0);

  const RigidPlacer placer(model);
  const int64_t chunks = (T + kSolveChunkFrames - 1) / kSolveChunkFrames;
  const int threads =
      static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(options.threads, chunks)));
  std::vector<std::unique_ptr<Worker>> workers;
  for (int w = 0; w < threads; ++w) workers.push_back(std::make_unique<Worker>(model));
  const Solver solver{
      model,  ik,     restart_ik, options,     placer,
      labels, column, &pose,      &iterations, options.ik_setup_path.empty() ? nullptr : &plan};
  const auto start = std::chrono::steady_clock::now();
  ParallelFor(0, chunks, threads, [&](int64_t chunk, int worker) {
    const int64_t begin = chunk * kSolveChunkFrames;
    const int64_t end = std::min<int64_t>(T, begin + kSolveChunkFrames);
    solver.SolveChunk(std::max<int64_t>(0, begin - kSolveWarmupFrames), begin, end,
                      workers[worker].get());
  });
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (options.smooth) Smooth(model, options, labels, column, &pose, &summary);

  summary.frames = T;
  double sum_squares = 0;
  int64_t usable = 0;
  for (int64_t t = 0; t < T; ++t) {
    const uint32_t s = pose.status[t];
    if (s & kPoseConverged) ++summary.converged;
    if (s & kPoseHitLimit) ++summary.hit_limit;
    if (s & kPoseTooFewMarkers) ++summary.too_few_markers;
    if (s & kPoseFailed) ++summary.failed;
    if (s & kPoseRecoveredFlip) ++summary.recovered;
    if (!(s & (kPoseConverged | kPoseTooFewMarkers | kPoseFailed))) ++summary.max_iterations;
    if (std::isfinite(pose.residual_rms_m[t])) {
      sum_squares += static_cast<double>(pose.residual_rms_m[t]) * pose.residual_rms_m[t];
      ++usable;
    }
  }
  summary.rms_residual_m = usable > 0 ? std::sqrt(sum_squares / usable) : kNaN;
  summary.median_iterations = Quantile(iterations, 0.5);
  summary.p99_iterations = Quantile(iterations, 0.99);

  WritePoseFile(options.output_path, pose,
                StageProvenance("mc-solve", options.command_line,
                                {options.input_path, options.model_path}, {options.input_path}));
  return summary;
}

}  // namespace mc
