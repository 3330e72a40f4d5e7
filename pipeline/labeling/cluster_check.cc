#include "pipeline/labeling/cluster_check.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>

#include "core/geometry/rigid_fit.h"

namespace mc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kOnLimit = 1e-6;  // rad or m: a coordinate this close stands on its limit

double RotationAngle(const Eigen::Matrix3d& r) {
  return std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0));
}

}  // namespace

ClusterChecker::ClusterChecker(const Model& model, const ClusterCheckOptions& options)
    : model_(model), options_(options) {
  const int M = model.num_markers();
  std::vector<int> weighted(model.num_links(), 0);
  for (int m = 0; m < M; ++m) {
    if (model.marker(m).weight > 0) ++weighted[model.marker(m).link];
  }
  KinematicsData rest(model);
  ForwardKinematics(model, model.DefaultPose(), &rest);
  for (int l = 0; l < model.num_links(); ++l) {
    if (weighted[l] < 3 || model.link(l).parent < 0) continue;
    Cluster c;
    c.link = l;
    for (int a = model.link(l).parent; a >= 0; a = model.link(a).parent) {
      if (weighted[a] > 0) {
        c.reference = a;
        break;
      }
    }
    if (c.reference < 0) continue;
    for (int a = l; a != c.reference; a = model.link(a).parent) c.chain_links.push_back(a);
    for (int m = 0; m < M; ++m) {
      if (model.marker(m).weight > 0 && model.marker(m).link == l) c.markers.push_back(m);
    }
    c.num_on_link = static_cast<int>(c.markers.size());
    // The parent's markers nearest the joint (a foot's ankle marker), closer
    // to it than to the parent's own origin.
    const int parent = model.link(l).parent;
    std::vector<std::pair<double, int>> near;
    for (int m = 0; m < M; ++m) {
      if (!(model.marker(m).weight > 0) || model.marker(m).link != parent) continue;
      const double d = (rest.marker_in_world[m] - rest.link_origin_in_world[l]).norm();
      const double to_parent = (rest.marker_in_world[m] - rest.link_origin_in_world[parent]).norm();
      if (d <= options.parent_reach_m && d < to_parent) near.push_back({d, m});
    }
    std::sort(near.begin(), near.end());
    for (const auto& [d, m] : near) {
      if (static_cast<int>(c.markers.size()) >= kMaxClusterMarkers) break;
      c.markers.push_back(m);
      c.parent_distance_m.push_back(d);
    }
    if (c.num_on_link > kMaxClusterMarkers) continue;
    c.rest_relative =
        rest.world_from_link_rotation[c.reference].transpose() * rest.world_from_link_rotation[l];
    clusters_.push_back(std::move(c));
  }
  turned_.reserve(clusters_.size());
  at_limit_.reserve(clusters_.size());
}

double ClusterChecker::Turn(int i, const KinematicsData& fk,
                            const Eigen::Matrix3d& world_from_link) const {
  const Cluster& c = clusters_[i];
  const Eigen::Matrix3d relative =
      fk.world_from_link_rotation[c.reference].transpose() * world_from_link;
  return RotationAngle(c.rest_relative.transpose() * relative);
}

double ClusterChecker::Turn(int i, const KinematicsData& fk) const {
  return Turn(i, fk, fk.world_from_link_rotation[clusters_[i].link]);
}

int ClusterChecker::Find(const KinematicsData& fk, const Eigen::VectorXd& q,
                         const int* point_of_marker) {
  turned_.clear();
  at_limit_.clear();
  if (!(options_.max_turn_rad > 0)) return 0;
  for (int i = 0; i < num_clusters(); ++i) {
    const Cluster& c = clusters_[i];
    int labeled = 0;
    for (int k = 0; k < c.num_on_link; ++k) labeled += point_of_marker[c.markers[k]] >= 0;
    if (labeled < 3) continue;
    if (Turn(i, fk) > options_.max_turn_rad) {
      turned_.push_back(i);
      at_limit_.push_back(0);
      continue;
    }
    bool limit = false;
    for (int l : c.chain_links) {
      const Link& link = model_.link(l);
      for (int d = link.first_dof; d < link.first_dof + link.num_dof && !limit; ++d) {
        const Dof& dof = model_.dof(d);
        limit = q[d] <= dof.lower + kOnLimit || q[d] >= dof.upper - kOnLimit;
      }
    }
    if (limit) {
      turned_.push_back(i);
      at_limit_.push_back(1);
    }
  }
  return static_cast<int>(turned_.size());
}

double ClusterChecker::FitScore(int i, const Eigen::Vector3d* points, const int* point_of_cluster,
                                Eigen::Matrix3d* world_from_link) const {
  const Cluster& c = clusters_[i];
  std::array<Eigen::Vector3d, kMaxClusterMarkers> source, target;
  int n = 0;
  for (int k = 0; k < c.num_on_link; ++k) {
    if (point_of_cluster[k] < 0) continue;
    source[n] = model_.marker(c.markers[k]).marker_in_link;
    target[n] = points[point_of_cluster[k]];
    ++n;
  }
  if (n < 3) return kInf;
  const std::optional<RigidFit> fit = FitRigid(std::span<const Eigen::Vector3d>(source.data(), n),
                                               std::span<const Eigen::Vector3d>(target.data(), n));
  if (!fit) return kInf;
  double sum = 0;
  for (int k = 0; k < n; ++k) {
    sum += (target[k] - (fit->rotation * source[k] + fit->translation)).squaredNorm();
  }
  int count = n;
  // A parent marker keeps its distance to the joint (the link's origin).
  for (size_t j = 0; j < c.parent_distance_m.size(); ++j) {
    const int p = point_of_cluster[c.num_on_link + j];
    if (p < 0) continue;
    const double e = (points[p] - fit->translation).norm() - c.parent_distance_m[j];
    sum += e * e;
    ++count;
  }
  *world_from_link = fit->rotation;
  return std::sqrt(sum / count);
}

bool ClusterChecker::Propose(int i, const KinematicsData& fk, const Eigen::Vector3d* points,
                             bool at_limit, int* point_of_marker) {
  const Cluster& c = clusters_[i];
  const int n = static_cast<int>(c.markers.size());
  std::array<int, kMaxClusterMarkers> current, trial, best;
  std::array<int, kMaxClusterMarkers> held;  // the labeled points
  int k = 0;
  for (int j = 0; j < n; ++j) {
    current[j] = point_of_marker[c.markers[j]];
    if (current[j] >= 0) held[k++] = current[j];
  }
  Eigen::Matrix3d rotation;
  const double current_score = FitScore(i, points, current.data(), &rotation);
  const double limit = std::isfinite(current_score) ? std::max(options_.fit_rise * current_score,
                                                               current_score + options_.fit_slack_m)
                                                    : options_.fit_slack_m;
  double best_score = kInf;
  // Every injective map of the k held points onto the n markers.
  std::fill(trial.begin(), trial.end(), -1);
  auto recurse = [&](auto&& self, int next) -> void {
    if (next == k) {
      if (std::equal(trial.begin(), trial.begin() + n, current.begin())) return;
      const double score = FitScore(i, points, trial.data(), &rotation);
      if (score <= limit && score < best_score && Turn(i, fk, rotation) <= options_.max_turn_rad) {
        best_score = score;
        best = trial;
      }
      return;
    }
    for (int j = 0; j < n; ++j) {
      if (trial[j] >= 0) continue;
      trial[j] = held[next];
      self(self, next + 1);
      trial[j] = -1;
    }
  };
  recurse(recurse, 0);
  if (!std::isfinite(best_score)) return false;
  for (int j = 0; j < n; ++j) point_of_marker[c.markers[j]] = best[j];
  return true;
}

}  // namespace mc
