#pragma once

// Turned clusters: a rigid link with three or more markers (a foot, the
// head) can be labeled turned as a whole (the head's four markers rotated by
// 180 degrees, a foot's heel and toe exchanged with its ankle and MT5): every
// marker then lies on a point and the rigid fit is almost as good as the right
// one, so neither the outlier test nor the pairwise swap check (swap_check.h),
// which exchanges one pair at a time and so breaks the link's shape, can undo
// it. What tells it apart is the joint: turned, the link stands at a rotation
// from its reference (the nearest ancestor link with markers: the shank for a
// foot, the thorax for the head) that no body reaches from rest (over
// max_turn_rad: an ankle or a neck does not turn by 110 degrees). On a model
// with joint limits the IK cannot follow a turned labeling that far: the
// chain then stands on a limit, and a relabeling must fit clearly better
// (limit_fit_fraction) to be proposed.
//
// A cluster is a link's markers plus the markers of its parent within
// parent_reach_m of the joint (a foot's ankle marker on the shank: the
// turned foot of CMU 02_05 took it along). Find() measures each cluster's
// turn at the solved pose; for a turned one, Propose() tries every way of
// giving its labeled points to its markers, scores each by the link's rigid
// fit (Kabsch on the link's markers, and the parent's markers' distance to
// the joint) and returns the best whose turn is plausible and whose fit is
// not clearly worse than the current one. The tracker then solves the whole
// body on it and keeps it on the IK residual (tracker.h).

#include <Eigen/Core>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"

namespace mc {

struct ClusterCheckOptions {
  // A cluster turned more than this from its rest rotation relative to its
  // reference is tried relabeled; 0: no cluster check.
  double max_turn_rad = 1.9;
  // Parent markers within this distance of the link's joint at rest join
  // its cluster.
  double parent_reach_m = 0.2;
  // A proposal's rigid-fit RMS may exceed the current labels' by at most
  // this factor or by fit_slack_m, whichever is more.
  double fit_rise = 2.0;
  double fit_slack_m = 0.005;
  // A cluster whose chain stands on a joint limit is tried too; a proposal
  // must then fit within this fraction of the current rigid-fit RMS (and the
  // whole-body RMS residual fall below it likewise, tracker.h).
  double limit_fit_fraction = 0.7;
  // (Validated with TrackerOptions, as its `cluster`.)
};

// Buffers sized once for a model: no allocation per call.
class ClusterChecker {
 public:
  // Markers per cluster at most (the enumeration is over n!/(n-k)! maps).
  static constexpr int kMaxClusterMarkers = 6;

  struct Cluster {
    int link = -1;
    int reference = -1;        // the nearest ancestor link with weighted markers
    std::vector<int> markers;  // the link's weighted markers, then the parent's near ones
    int num_on_link = 0;
    std::vector<double> parent_distance_m;  // per parent marker: to the joint, at rest
    std::vector<int> chain_links;           // links after `reference` down to `link`
    Eigen::Matrix3d rest_relative;          // reference_from_link rotation at rest
  };

  ClusterChecker(const Model& model, const ClusterCheckOptions& options);
  ClusterChecker(const ClusterChecker&) = delete;
  ClusterChecker& operator=(const ClusterChecker&) = delete;

  int num_clusters() const { return static_cast<int>(clusters_.size()); }
  const Cluster& cluster(int i) const { return clusters_[i]; }

  // The turn (rad) of cluster i's link from its rest rotation relative to its
  // reference, at the pose of fk.
  double Turn(int i, const KinematicsData& fk) const;
  // The same with the link's world rotation given.
  double Turn(int i, const KinematicsData& fk, const Eigen::Matrix3d& world_from_link) const;

  // The clusters turned over max_turn_rad at fk (pose q), or whose chain
  // stands on a joint limit, with at least three labeled markers on the link
  // (their indices in turned(), and whether by a limit only in at_limit());
  // returns how many.
  int Find(const KinematicsData& fk, const Eigen::VectorXd& q, const int* point_of_marker);
  const std::vector<int>& turned() const { return turned_; }
  const std::vector<char>& at_limit() const { return at_limit_; }

  // For cluster i: the best other labeling of its labeled points among its
  // markers (every point kept) with a plausible turn; false when none fits.
  // On true, point_of_marker holds it (the other markers' labels untouched).
  // at_limit: the cluster was found by a limit (a proposal must fit clearly
  // better).
  bool Propose(int i, const KinematicsData& fk, const Eigen::Vector3d* points, bool at_limit,
               int* point_of_marker);

  // The rigid-fit RMS (m) of cluster i with its markers on `point_of_cluster`
  // (per cluster marker, -1 none); writes the link's fitted world rotation.
  // Infinite when fewer than three link markers have a point.
  double FitScore(int i, const Eigen::Vector3d* points, const int* point_of_cluster,
                  Eigen::Matrix3d* world_from_link) const;

 private:
  const Model& model_;
  ClusterCheckOptions options_;
  std::vector<Cluster> clusters_;
  std::vector<int> turned_;
  std::vector<char> at_limit_;
};

}  // namespace mc
