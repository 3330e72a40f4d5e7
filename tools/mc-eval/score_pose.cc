#include "tools/mc-eval/score_pose.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "core/geometry/rotation.h"
#include "core/kinematics/kinematics.h"
#include "core/util/error.h"

namespace mc {
namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

// The link part of a coordinate name "<link>.<coordinate>".
std::string LinkOf(const std::string& coordinate) {
  const size_t dot = coordinate.rfind('.');
  return dot == std::string::npos ? coordinate : coordinate.substr(0, dot);
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string text = "[";
  for (size_t i = 0; i < names.size(); ++i) text += (i > 0 ? ", " : "") + names[i];
  return text + "]";
}

bool AllFinite(const Eigen::VectorXd& v) { return v.allFinite(); }

// For every coordinate of `model`, its index in the truth's q (by name, in any
// order); throws when a joint's set of coordinates differs between the
// estimate and the truth (another joint type, or a joint only one side has).
std::vector<int> TruthCoordinateIndex(const Model& model, const TruthData& truth) {
  std::map<std::string, std::vector<std::string>> truth_by_link;
  std::map<std::string, int> truth_index;
  for (int i = 0; i < truth.num_coordinates(); ++i) {
    truth_by_link[LinkOf(truth.coordinate_names[i])].push_back(truth.coordinate_names[i]);
    truth_index[truth.coordinate_names[i]] = i;
  }
  for (const auto& [link, names] : truth_by_link) {
    if (model.FindLink(link) < 0) {
      throw InputError("", "/truth/coordinate_names",
                       "the truth moves joint '" + link + "' (" + JoinNames(names) +
                           "), which the pose file's model does not have",
                       "score a pose of the same model as the truth");
    }
  }
  for (const Link& link : model.links()) {
    std::vector<std::string> estimated;
    for (int d = link.first_dof; d < link.first_dof + link.num_dof; ++d) {
      estimated.push_back(model.dof(d).name);
    }
    const auto it = truth_by_link.find(link.name);
    const std::vector<std::string> true_names =
        it == truth_by_link.end() ? std::vector<std::string>{} : it->second;
    std::vector<std::string> estimated_sorted = estimated, true_sorted = true_names;
    std::sort(estimated_sorted.begin(), estimated_sorted.end());
    std::sort(true_sorted.begin(), true_sorted.end());
    if (estimated_sorted != true_sorted) {
      throw InputError("", "/truth/coordinate_names",
                       "joint '" + link.name + "' has the coordinates " + JoinNames(estimated) +
                           " in the pose file but " + JoinNames(true_names) + " in the truth",
                       "score a pose of the same model (joint types) as the truth");
    }
  }
  std::vector<int> index(model.num_dof());
  for (int d = 0; d < model.num_dof(); ++d) index[d] = truth_index.at(model.dof(d).name);
  return index;
}

}  // namespace

PoseScore ScorePose(const PoseData& pose, const Model& model, const TruthData& truth) {
  const int64_t frames = pose.num_frames;
  RequireSameFrames(truth, frames);
  RequireTruthPart(!truth.q.empty(), "/truth/q", "joint coordinates q");
  if (model.num_dof() != pose.num_coordinates()) {
    throw InputError("", "/coordinate_names",
                     "the file has " + std::to_string(pose.num_coordinates()) +
                         " coordinates but its model in /model has " +
                         std::to_string(model.num_dof()),
                     "write the pose with the model it was solved with");
  }
  for (int d = 0; d < model.num_dof(); ++d) {
    if (model.dof(d).name != pose.coordinate_names[d]) {
      throw InputError("", "/coordinate_names[" + std::to_string(d) + "]",
                       "is '" + pose.coordinate_names[d] + "' but the model in /model has '" +
                           model.dof(d).name + "' there",
                       "write the pose with the model it was solved with");
    }
  }
  const std::vector<int> truth_index = TruthCoordinateIndex(model, truth);

  PoseScore score;
  score.frames = frames;
  std::vector<int> joint_links;
  for (int l = 0; l < model.num_links(); ++l) {
    const Link& link = model.link(l);
    bool rotational = false;
    for (int d = link.first_dof; d < link.first_dof + link.num_dof; ++d) {
      rotational = rotational || model.dof(d).rotational;
    }
    if (!rotational) continue;
    joint_links.push_back(l);
    score.joints.push_back({link.name, l, kEvalNaN, kEvalNaN});
  }
  std::vector<ErrorStats> joint_errors(joint_links.size());
  ErrorStats root_errors;
  KinematicsData true_data(model), estimated_data(model);
  const int dof = model.num_dof();
  const int truth_dof = truth.num_coordinates();
  Eigen::VectorXd q_true(dof), q_estimated(dof);
  for (int64_t f = 0; f < frames; ++f) {
    for (int d = 0; d < dof; ++d) {
      q_estimated[d] = pose.q[static_cast<size_t>(f) * dof + d];
      q_true[d] = truth.q[static_cast<size_t>(f) * truth_dof + truth_index[d]];
    }
    if (!AllFinite(q_estimated) || !AllFinite(q_true)) {
      ++score.unscored_frames;
      continue;
    }
    ++score.scored_frames;
    for (size_t j = 0; j < joint_links.size(); ++j) {
      const Eigen::Matrix3d r_true = LinkLocalRotation(model, joint_links[j], q_true);
      const Eigen::Matrix3d r_estimated = LinkLocalRotation(model, joint_links[j], q_estimated);
      joint_errors[j].Add(kDegPerRad * LogSO3(r_true.transpose() * r_estimated).norm());
    }
    ForwardKinematics(model, q_true, &true_data);
    ForwardKinematics(model, q_estimated, &estimated_data);
    root_errors.Add(
        1e3 * (estimated_data.link_origin_in_world[0] - true_data.link_origin_in_world[0]).norm());
  }
  ErrorStats all_joints;
  for (size_t j = 0; j < joint_links.size(); ++j) {
    score.joints[j].rms_deg = joint_errors[j].Rms();
    score.joints[j].max_deg = joint_errors[j].Max();
    all_joints.Merge(joint_errors[j]);
  }
  score.angle_rms_deg = all_joints.Rms();
  score.angle_max_deg = all_joints.Max();
  score.root_rms_mm = root_errors.Rms();
  score.root_max_mm = root_errors.Max();

  ErrorStats residual_rms, residual_max;
  for (float r : pose.residual_rms_m) {
    if (std::isfinite(r)) residual_rms.Add(1e3 * r);
  }
  for (float r : pose.residual_max_m) {
    if (std::isfinite(r)) residual_max.Add(1e3 * r);
  }
  score.residual_rms_mm = residual_rms.Rms();
  score.residual_max_mm = residual_max.Max();
  return score;
}

}  // namespace mc
