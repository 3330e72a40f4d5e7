#include "pipeline/labeling/start.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/kinematics/kinematics.h"
#include "core/util/options_check.h"
#include "core/util/parallel.h"
#include "core/util/statistics.h"
#include "pipeline/labeling/assignment.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

void StartOptions::Validate() const {
  Require(yaw_steps >= 1, "StartOptions", "yaw_steps", "must be >= 1");
  Require(!gate_schedule_m.empty(), "StartOptions", "gate_schedule_m", "must not be empty");
  for (double g : gate_schedule_m)
    Require(g > 0 && std::isfinite(g), "StartOptions", "gate_schedule_m", "must be > 0");
  for (double g : second_schedule_m)
    Require(g > 0 && std::isfinite(g), "StartOptions", "second_schedule_m", "must be > 0");
  Require(accept_gate_m > 0 && std::isfinite(accept_gate_m), "StartOptions", "accept_gate_m",
          "must be > 0");
  Require(min_fraction >= 0 && min_fraction <= 1, "StartOptions", "min_fraction",
          "must be in [0, 1]");
  Require(fallback_fraction >= 0 && fallback_fraction <= min_fraction, "StartOptions",
          "fallback_fraction", "must be in [0, min_fraction]");
  Require(confirm_fraction >= 0 && confirm_fraction <= 1, "StartOptions", "confirm_fraction",
          "must be in [0, 1]");
  Require(fallback_tries >= 1, "StartOptions", "fallback_tries", "must be >= 1");
  Require(centroid_radius_m > 0, "StartOptions", "centroid_radius_m", "must be > 0");
  ik.Validate();
}

struct StartSearch::Worker {
  Worker(const Model& model, int max_points)
      : fk(model),
        ik(model),
        q(model.num_dof()),
        first_q(model.num_dof()),
        predicted(model.num_markers()),
        gate(model.num_markers(), 0),
        labels(model.num_markers(), -1),
        targets(model.num_markers(), 3) {
    assigner.Reserve(model.num_markers(), max_points);
  }
  KinematicsData fk;
  MarkerIkWorkspace ik;
  LabelAssigner assigner;
  Eigen::VectorXd q, first_q;  // first_q: the pose the first descent reached
  std::vector<Eigen::Vector3d> predicted;
  std::vector<double> gate;
  std::vector<int> labels;
  MarkerPositions targets;
  MarkerIkSummary summary;
};

StartSearch::StartSearch(const Model& model, const StartOptions& options, const Eigen::Vector3d& up,
                         int threads, int max_points)
    : model_(model),
      options_(options),
      up_(up.normalized()),
      threads_(std::max(1, threads)),
      default_pose_(model.DefaultPose()) {
  options_.Validate();
  KinematicsData fk(model);
  ForwardKinematics(model, default_pose_, &fk);
  default_markers_ = fk.marker_in_world;
  default_centroid_.setZero();
  int n = 0;
  for (int m = 0; m < model.num_markers(); ++m) {
    if (model.marker(m).weight > 0) default_centroid_ += default_markers_[m], ++n;
  }
  if (n > 0) default_centroid_ /= n;
  for (int w = 0; w < threads_; ++w)
    workers_.push_back(std::make_unique<Worker>(model, max_points));
}

StartSearch::~StartSearch() = default;

StartResult StartSearch::Find(const Eigen::Vector3d* points, int num_points) {
  const int M = model_.num_markers();
  StartResult result;
  std::vector<Eigen::Vector3d> usable;
  for (int p = 0; p < num_points; ++p) {
    if (points[p].allFinite()) usable.push_back(points[p]);
  }
  if (static_cast<int>(usable.size()) < options_.ik.min_markers) return result;

  // Robust centroid: the component-wise median, then the mean of the points
  // within centroid_radius_m of it across the up axis.
  Eigen::Vector3d median;
  {
    std::vector<double> c(usable.size());
    for (int k = 0; k < 3; ++k) {
      for (size_t i = 0; i < usable.size(); ++i) c[i] = usable[i][k];
      median[k] = MedianInPlace(std::span<double>(c));
    }
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  int near = 0;
  for (const Eigen::Vector3d& x : usable) {
    Eigen::Vector3d d = x - median;
    d -= d.dot(up_) * up_;
    if (d.norm() <= options_.centroid_radius_m) centroid += x, ++near;
  }
  centroid = near > 0 ? Eigen::Vector3d(centroid / near) : median;

  const bool free_root = model_.num_links() > 0 && model_.link(0).joint.type == JointType::kFree;
  const int hypotheses = free_root ? (options_.search_heading ? options_.yaw_steps : 1) : 1;
  // The models stand with z up; turn that onto the world's up first.
  const Eigen::Matrix3d align =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), up_).toRotationMatrix();
  KinematicsData default_fk(model_);
  ForwardKinematics(model_, default_pose_, &default_fk);
  const Rigid3d world_from_root(default_fk.world_from_link_rotation[0],
                                default_fk.link_origin_in_world[0]);
  const Rigid3d joint_from_parent =
      model_.num_links() > 0 ? model_.link(0).parent_from_joint.Inverse() : Rigid3d();

  struct Outcome {
    Eigen::VectorXd q;
    int explained = -1;
    double rms = kNaN;
  };
  std::vector<Outcome> outcomes(hypotheses);
  int weighted = 0;
  for (int m = 0; m < M; ++m) weighted += model_.marker(m).weight > 0 ? 1 : 0;
  ParallelFor(0, hypotheses, threads_, [&](int64_t h, int w) {
    Worker& worker = *workers_[w];
    Eigen::VectorXd& q = worker.q;
    q = default_pose_;
    if (free_root) {
      const double yaw = 2 * kPi * static_cast<double>(h) / hypotheses;
      const Eigen::Matrix3d rotation = Eigen::AngleAxisd(yaw, up_).toRotationMatrix() * align;
      const Rigid3d motion(rotation, centroid - rotation * default_centroid_);
      const Rigid3d joint_motion = joint_from_parent * motion * world_from_root;
      q.segment<3>(0) = joint_motion.translation;
      q.segment<3>(3) =
          RotationVectorNear(joint_motion.rotation.toRotationMatrix(), default_pose_.segment<3>(3));
    }
    AssignmentInput input;
    input.predicted = worker.predicted.data();
    input.gate_m = worker.gate.data();
    input.num_markers = M;
    input.points = points;
    input.num_points = num_points;
    auto label = [&](double gate) {
      ForwardKinematics(model_, q, &worker.fk);
      for (int m = 0; m < M; ++m) {
        worker.predicted[m] = worker.fk.marker_in_world[m];
        worker.gate[m] = model_.marker(m).weight > 0 ? gate : 0.0;
      }
      return worker.assigner.Assign(AssignmentMethod::kExact, input, worker.labels.data());
    };
    // Label, solve, shrink the gate; then shrink it again from where that got.
    auto descend = [&](const std::vector<double>& schedule) {
      for (double gate : schedule) {
        label(gate);
        for (int m = 0; m < M; ++m) {
          if (worker.labels[m] >= 0) {
            worker.targets.row(m) = points[worker.labels[m]].transpose();
          } else {
            worker.targets.row(m).setConstant(kNaN);
          }
        }
        SolveMarkerIk(model_, options_.ik, worker.targets, &q, &worker.ik, &worker.summary);
        if (!worker.summary.IsSolutionUsable()) return false;
      }
      return true;
    };
    AssignmentResult final_labels;
    if (descend(options_.gate_schedule_m)) {
      final_labels = label(options_.accept_gate_m);
      // Kept only where it explains more markers: it also moves DOF that no
      // marker holds, and a start otherwise as good is best left as it was
      // (CMU 131_01 with 20 markers then tracks a fast foot worse).
      // Only for a hypothesis that could be accepted: a heading far off
      // (or a frame without the subject) gains nothing and costs time.
      if (final_labels.num_labeled < weighted &&
          final_labels.num_labeled >= options_.min_fraction * weighted &&
          !options_.second_schedule_m.empty()) {
        worker.first_q = q;
        const int first_labeled = final_labels.num_labeled;
        if (descend(options_.second_schedule_m)) final_labels = label(options_.accept_gate_m);
        if (!worker.summary.IsSolutionUsable() || final_labels.num_labeled <= first_labeled) {
          q = worker.first_q;
          final_labels = label(options_.accept_gate_m);
        }
      }
    } else {
      final_labels = label(options_.accept_gate_m);
    }
    double sum = 0;
    for (int m = 0; m < M; ++m) {
      if (worker.labels[m] >= 0)
        sum += (points[worker.labels[m]] - worker.predicted[m]).squaredNorm();
    }
    Outcome& outcome = outcomes[h];
    outcome.q = q;
    outcome.explained = final_labels.num_labeled;
    outcome.rms = final_labels.num_labeled > 0 ? std::sqrt(sum / final_labels.num_labeled) : kNaN;
  });

  int best = 0;
  for (int h = 1; h < hypotheses; ++h) {
    const Outcome& a = outcomes[h];
    const Outcome& b = outcomes[best];
    if (a.explained > b.explained || (a.explained == b.explained && a.rms < b.rms)) best = h;
  }
  result.q = outcomes[best].q;
  result.explained = outcomes[best].explained;
  result.rms_m = outcomes[best].rms;
  result.hypotheses = hypotheses;
  result.accepted = result.explained >= options_.ik.min_markers &&
                    result.explained >= options_.min_fraction * weighted;
  return result;
}

}  // namespace mc
