#include "pipeline/labeling/relabel.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace mc {

Relabeler::Relabeler(const Model& model, const RelabelOptions& options, int max_points)
    : model_(model),
      options_(options),
      link_neighbours_(model.num_links()),
      link_subtree_(model.num_links()),
      link_weighted_markers_(model.num_links(), 0),
      rest_pose_(model.DefaultPose()),
      link_labeled_(model.num_links(), 0),
      link_seed_(model.num_links(), 0),
      link_in_region_(model.num_links(), 0),
      region_(model.num_markers(), 0),
      seed_kind_(model.num_markers(), kNoSeed),
      seed_radius_(model.num_markers(), 0),
      saved_labels_(model.num_markers(), -1),
      saved_residual_(model.num_markers(), 0),
      saved_q_(model.num_dof()),
      saved_markers_(model.num_markers(), Eigen::Vector3d::Zero()),
      saved_origins_(model.num_links(), Eigen::Vector3d::Zero()),
      icp_labels_(model.num_markers(), -1),
      best_labels_(model.num_markers(), -1),
      best_residual_(model.num_markers(), 0),
      best_q_(model.num_dof()),
      predicted_(model.num_markers(), Eigen::Vector3d::Zero()),
      gate_(model.num_markers(), 0),
      taken_(std::max(1, max_points), 0),
      fixed_(model.num_markers(), 0),
      region_motion_(model.num_dof()),
      rest_prior_(model.num_dof()) {
  assigner_.Reserve(model.num_markers(), max_points);
  for (int l = 0; l < model.num_links(); ++l) {
    link_neighbours_[l].push_back(l);
    if (model.link(l).parent >= 0) link_neighbours_[l].push_back(model.link(l).parent);
    for (int c : model.Children(l)) link_neighbours_[l].push_back(c);
  }
  // Parents come before children: every link joins its ancestors' subtrees.
  for (int l = 0; l < model.num_links(); ++l) {
    for (int a = l; a >= 0; a = model.link(a).parent) link_subtree_[a].push_back(l);
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    if (model.marker(m).weight > 0) ++link_weighted_markers_[model.marker(m).link];
  }
  input_.predicted = predicted_.data();
  input_.gate_m = gate_.data();
  input_.num_markers = model.num_markers();
  input_.taken = taken_.data();
  input_.fixed = fixed_.data();
}

bool Relabeler::Run(const RelabelFrame& frame, FrameFit* fit, uint8_t* exchanged,
                    uint8_t* new_label) {
  if (!Begin(frame, fit)) return false;
  const bool icp_kept = !reach_only_ && Icp();
  bool found = icp_kept || (!reach_only_ && LinkPairExchanges());
  // Hand-overs also when the ICP was kept: they compete with it.
  if (!reach_only_ && (!found || icp_kept)) found = HandOvers(icp_labels_) || found;
  if (!found) found = ReachTries();
  if (!found && !reach_only_) found = FromRest();
  Finish(found, exchanged, new_label);
  return found;
}

bool Relabeler::Begin(const RelabelFrame& frame, FrameFit* fit) {
  MC_CHECK(frame.num_points <= static_cast<int>(taken_.size()))
      << frame.num_points << " points, sized for " << taken_.size();
  frame_ = frame;
  fit_ = fit;
  input_.points = frame.points;
  input_.num_points = frame.num_points;
  const int M = model_.num_markers();
  const std::vector<int>& labels = fit->labels();
  // Seeds: unlabeled markers with a free point near their solved position.
  std::fill(region_.begin(), region_.end(), 0);
  std::fill(link_labeled_.begin(), link_labeled_.end(), 0);
  std::fill(link_seed_.begin(), link_seed_.end(), 0);
  std::fill(link_in_region_.begin(), link_in_region_.end(), 0);
  for (int m = 0; m < M; ++m) {
    if (labels[m] >= 0) link_labeled_[model_.marker(m).link] = 1;
  }
  bool any = false, any_reach = false;
  start_gate_ = options_.relabel_gate_m;
  {
    const KinematicsData& fk = fit->SolvedKinematics();
    std::copy(fk.marker_in_world.begin(), fk.marker_in_world.end(), saved_markers_.begin());
    std::copy(fk.link_origin_in_world.begin(), fk.link_origin_in_world.end(),
              saved_origins_.begin());
    for (int m = 0; m < M; ++m) {
      if (frame.fixed[m]) continue;
      const double radius =
          std::min(2 * options_.relabel_gate_m,
                   options_.relabel_gate_m + options_.gap_gate_growth_m * frame.frames_unseen[m]);
      seed_radius_[m] = radius;
      const double r2 = radius * radius;
      seed_kind_[m] = kNoSeed;
      for (int p = 0; p < frame.num_points && seed_kind_[m] == kNoSeed; ++p) {
        if (!frame.taken[p] && (frame.points[p] - fk.marker_in_world[m]).squaredNorm() < r2) {
          seed_kind_[m] = kNearSeed;
        }
      }
      // A fast limb held at its last pose can be farther than that from its
      // points; one it could reach makes it a seed for the reach tries only.
      for (int p = 0; p < frame.num_points && seed_kind_[m] == kNoSeed; ++p) {
        if (!frame.taken[p] && WithinReach(m, frame.points[p])) seed_kind_[m] = kReachSeed;
      }
      any = any || seed_kind_[m] == kNearSeed;
      any_reach = any_reach || seed_kind_[m] == kReachSeed;
    }
  }
  if (!any && !any_reach) return false;
  // The near seeds' regions, or where there are none, the reach seeds'.
  const uint8_t kind = any ? kNearSeed : kReachSeed;
  reach_only_ = kind == kReachSeed;
  auto add_link = [&](int l) {
    for (int k = 0; k < M; ++k) {
      if (model_.marker(k).link == l && model_.marker(k).weight > 0) region_[k] = 1;
    }
    link_in_region_[l] = 1;
  };
  for (int m = 0; m < M; ++m) {
    if (frame.fixed[m] || seed_kind_[m] != kind) continue;
    start_gate_ = std::max(start_gate_, seed_radius_[m]);
    const int link = model_.marker(m).link;
    link_seed_[link] = 1;
    for (int l : link_neighbours_[link]) add_link(l);
    int top = link;
    while (!link_labeled_[top] && model_.link(top).parent >= 0) top = model_.link(top).parent;
    if (top != link) {
      for (int l : link_subtree_[top]) add_link(l);
    }
  }
  old_labeled_ = 0;
  for (int m = 0; m < M; ++m) old_labeled_ += labels[m] >= 0 ? 1 : 0;
  std::copy(labels.begin(), labels.end(), saved_labels_.begin());
  std::copy(fit->residual().begin(), fit->residual().end(), saved_residual_.begin());
  saved_q_ = fit->q();
  saved_status_ = fit->summary().status;
  best_labeled_ = old_labeled_;
  ties_by_motion_ = false;
  best_motion_ = std::numeric_limits<double>::infinity();
  return true;
}

void Relabeler::FreeRegion(bool release) {
  std::vector<int>& labels = fit_->labels();
  std::fill(taken_.begin(), taken_.begin() + frame_.num_points, 0);
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (release && region_[m]) labels[m] = -1;
    fixed_[m] = region_[m] && labels[m] < 0 ? 0 : 1;
    if (labels[m] >= 0) taken_[labels[m]] = 1;
  }
}

void Relabeler::LabelRegionAroundSolvedPose(double gate, const Eigen::VectorXd& prior) {
  const KinematicsData& fk = fit_->SolvedKinematics();
  for (int m = 0; m < model_.num_markers(); ++m) {
    predicted_[m] = fk.marker_in_world[m];
    gate_[m] = region_[m] ? gate : 0.0;
  }
  assigner_.Assign(AssignmentMethod::kExact, input_, fit_->labels().data());
  fit_->SetTargets(frame_.points);
  fit_->Solve(prior);
}

void Relabeler::RelabelRegion(const Eigen::VectorXd& prior) {
  FreeRegion(/*release=*/true);
  const double schedule[] = {1.0, 0.75, 0.55, 0.4, 0.28, 0.18, 0.0};
  for (double fraction : schedule) {
    LabelRegionAroundSolvedPose(std::max(options_.gate_m, fraction * start_gate_), prior);
    if (!fit_->usable()) break;
  }
}

bool Relabeler::SolveAndCompleteRegion(double completion_gate) {
  fit_->SetTargets(frame_.points);
  fit_->q() = saved_q_;
  fit_->Solve(*frame_.prior);
  if (!fit_->usable()) return false;
  FreeRegion(/*release=*/false);
  LabelRegionAroundSolvedPose(completion_gate, *frame_.prior);
  fit_->DropOutliers(frame_.limit_m, options_.max_outlier_drops, *frame_.prior);
  return KeepBest();
}

double Relabeler::RegionMotion() {
  Difference(model_, saved_q_, fit_->q(), region_motion_);
  double sum = 0;
  for (int l = 0; l < model_.num_links(); ++l) {
    const Link& link = model_.link(l);
    if (link_in_region_[l]) {
      sum += region_motion_.segment(link.first_dof, link.num_dof).squaredNorm();
    }
  }
  return sum;
}

bool Relabeler::KeepBest() {
  const int labeled = fit_->LabeledWithinLimit(frame_.limit_m);
  if (labeled < best_labeled_ || labeled < 0) return false;
  const double motion = ties_by_motion_ ? RegionMotion() : 0.0;
  if (labeled == best_labeled_ && !(ties_by_motion_ && motion < best_motion_)) return false;
  best_labeled_ = labeled;
  best_motion_ = motion;
  std::copy(fit_->labels().begin(), fit_->labels().end(), best_labels_.begin());
  std::copy(fit_->residual().begin(), fit_->residual().end(), best_residual_.begin());
  best_q_ = fit_->q();
  best_status_ = fit_->summary().status;
  return true;
}

bool Relabeler::Icp() {
  RelabelRegion(*frame_.prior);
  // Before the outlier test: the points the ICP gave may belong to other
  // markers of the region (HandOvers).
  std::copy(fit_->labels().begin(), fit_->labels().end(), icp_labels_.begin());
  fit_->DropOutliers(frame_.limit_m, options_.max_outlier_drops, *frame_.prior);
  return KeepBest();
}

bool Relabeler::LinkPairExchanges() {
  // A labeled pair on a seed's link may hold a swap that keeps the seed out
  // (two markers of a foot exchanged turn it, and its third marker's point
  // is then off its prediction): exchange each such pair, label the region's
  // unlabeled markers around the pose solved on that, and keep the first
  // that labels more markers within the limit.
  const int M = model_.num_markers();
  std::vector<int>& labels = fit_->labels();
  for (int a = 0; a < M; ++a) {
    if (saved_labels_[a] < 0 || !link_seed_[model_.marker(a).link]) continue;
    for (int b = a + 1; b < M; ++b) {
      if (saved_labels_[b] < 0 || model_.marker(b).link != model_.marker(a).link) continue;
      std::copy(saved_labels_.begin(), saved_labels_.end(), labels.begin());
      std::swap(labels[a], labels[b]);
      if (SolveAndCompleteRegion(options_.gate_m)) return true;
    }
  }
  return false;
}

bool Relabeler::HandOvers(const std::vector<int>& icp_labels) {
  // The ICP can settle with one marker of a hidden chain on another's point
  // (a shank's ankle marker on the toe's point of a foot kicked far from its
  // held pose), leaving that marker out: hand each point the ICP gave a
  // hidden marker to the markers it left unlabeled on the same chain (where
  // that point is near them), solve on it and label the rest around that;
  // the labeling with the most markers within the limit wins, the ICP's
  // included. Only where the chain's markers over-determine its joints: with
  // one marker per ball joint a wrong point fits as well as the right one.
  const int M = model_.num_markers();
  std::vector<int>& labels = fit_->labels();
  bool kept = false;
  int tries = 0;
  for (int a = 0; a < M && tries < kMaxHandOvers; ++a) {
    const int link_a = model_.marker(a).link;
    if (!region_[a] || icp_labels[a] < 0 || saved_labels_[a] >= 0) continue;
    const Eigen::Vector3d& point = frame_.points[icp_labels[a]];
    for (int u = 0; u < M && tries < kMaxHandOvers; ++u) {
      const int link_u = model_.marker(u).link;
      if (u == a || !region_[u] || icp_labels[u] >= 0 || link_labeled_[link_u] ||
          (point - saved_markers_[u]).squaredNorm() >= seed_radius_[u] * seed_radius_[u] ||
          !OnOneChain(link_a, link_u) || !HiddenChainOverdetermined(link_u)) {
        continue;
      }
      ++tries;
      std::copy(icp_labels.begin(), icp_labels.end(), labels.begin());
      labels[u] = labels[a];
      labels[a] = -1;
      kept = SolveAndCompleteRegion(options_.gate_m) || kept;
    }
  }
  return kept;
}

bool Relabeler::IsSavedLabel(int point) const {
  return std::find(saved_labels_.begin(), saved_labels_.end(), point) != saved_labels_.end();
}

bool Relabeler::ReachTries() {
  // A fast limb (a kick, a punch at 30 Hz: 10-15 cm per frame) whose markers
  // all fell out of their gates is held at its last pose while it moves on,
  // and the ICP from there finds nothing within its gates. Each free point
  // the chain could reach from its labeled parent is given to one of its
  // unlabeled markers; the chain is solved on it and its other markers
  // labeled around that. A lone marker on ball joints fits any point (a
  // ghost as well), so such a try must label two more markers; among tries
  // that label as many, the one turning the region's joints least wins (a
  // chain's two markers exchanged fit it as well, with a joint folded back).
  const int M = model_.num_markers();
  std::vector<int>& labels = fit_->labels();
  const int min_labeled = best_labeled_;
  best_labeled_ = old_labeled_ + 2;
  ties_by_motion_ = true;
  bool kept = false;
  int tries = 0;
  for (int u = 0; u < M && tries < kMaxReachTries; ++u) {
    if (!region_[u] || saved_labels_[u] >= 0) continue;
    for (int p = 0; p < frame_.num_points && tries < kMaxReachTries; ++p) {
      if (IsSavedLabel(p) || !WithinReach(u, frame_.points[p])) continue;
      ++tries;
      std::copy(saved_labels_.begin(), saved_labels_.end(), labels.begin());
      labels[u] = p;
      // The chain's other joints are still at their held values: its
      // other markers get the widest tracking gate.
      kept = SolveAndCompleteRegion(options_.max_gate_m) || kept;
    }
  }
  if (!kept) best_labeled_ = min_labeled;
  ties_by_motion_ = false;
  return kept;
}

bool Relabeler::FromRest() {
  // A limb hidden for long is far from the pose it was held in, and the ICP
  // from there can settle on the wrong points. Every link of the region
  // starts again from the model's rest pose, its labeled links too: joints
  // that their markers leave free (an upper arm's twist with the elbow
  // marker alone, a start search's guess for a forearm hidden at the start)
  // can hold a limb where no local step fits its markers again.
  rest_prior_ = *frame_.prior;
  Eigen::VectorXd& q = fit_->q();
  q = saved_q_;
  bool moved = false;
  for (int l = 0; l < model_.num_links(); ++l) {
    const Link& link = model_.link(l);
    if (link.num_dof == 0 || link.parent < 0 || !link_in_region_[l]) continue;
    q.segment(link.first_dof, link.num_dof) = rest_pose_.segment(link.first_dof, link.num_dof);
    rest_prior_.segment(link.first_dof, link.num_dof) =
        rest_pose_.segment(link.first_dof, link.num_dof);
    moved = true;
  }
  if (!moved) return false;
  std::copy(saved_labels_.begin(), saved_labels_.end(), fit_->labels().begin());
  RelabelRegion(rest_prior_);
  fit_->DropOutliers(frame_.limit_m, options_.max_outlier_drops, *frame_.prior);
  return KeepBest();
}

void Relabeler::Finish(bool kept, uint8_t* exchanged, uint8_t* new_label) {
  std::vector<int>& labels = fit_->labels();
  if (kept) {
    std::copy(best_labels_.begin(), best_labels_.end(), labels.begin());
    std::copy(best_residual_.begin(), best_residual_.end(), fit_->residual().begin());
    fit_->q() = best_q_;
    fit_->summary().status = best_status_;
    fit_->SetTargets(frame_.points);
    for (int m = 0; m < model_.num_markers(); ++m) {
      if (labels[m] >= 0 && labels[m] != saved_labels_[m]) {
        if (saved_labels_[m] >= 0) {
          exchanged[m] = 1;
          new_label[m] = 0;
        } else {
          new_label[m] = 1;
        }
      }
    }
    return;
  }
  // Not better: the labels and pose before.
  std::copy(saved_labels_.begin(), saved_labels_.end(), labels.begin());
  std::copy(saved_residual_.begin(), saved_residual_.end(), fit_->residual().begin());
  fit_->q() = saved_q_;
  fit_->summary().status = saved_status_;
  fit_->SetTargets(frame_.points);
}

bool Relabeler::OnOneChain(int link_a, int link_b) const {
  auto below = [&](int top, int l) {
    for (; l >= 0; l = model_.link(l).parent) {
      if (l == top) return true;
    }
    return false;
  };
  return below(link_a, link_b) || below(link_b, link_a);
}

bool Relabeler::WithinReach(int m, const Eigen::Vector3d& point) const {
  // The hidden chain's first link below the nearest labeled one; its joint
  // sits where the labeled parent puts it.
  // Only markers the last frame lost too: a limb that was labeled there is
  // near its held pose, and the other relabelings handle it.
  const int link = model_.marker(m).link;
  if (link_labeled_[link] || !(model_.marker(m).weight > 0) || frame_.frames_unseen[m] < 1) {
    return false;
  }
  int first = link;
  double reach = model_.marker(m).marker_in_link.norm();
  for (;;) {
    const Link& l = model_.link(first);
    if (l.parent < 0) return false;  // no labeled ancestor
    for (int d = l.first_dof; d < l.first_dof + l.num_dof; ++d) {
      if (!model_.dof(d).rotational) return false;  // reach unbounded
    }
    if (link_labeled_[l.parent]) break;
    reach += l.parent_from_joint.translation.norm();
    first = l.parent;
  }
  const double distance = (point - saved_origins_[first]).norm();
  // A marker on the first link itself lies on a sphere about its joint.
  const double tolerance = std::max(frame_.limit_m, kReachToleranceM);
  const double nearest = link == first ? reach - tolerance : 0.0;
  return distance <= reach + tolerance && distance >= nearest;
}

bool Relabeler::HiddenChainOverdetermined(int link) const {
  int dof = 0, markers = 0;
  for (int l = link; l >= 0 && !link_labeled_[l]; l = model_.link(l).parent) {
    dof += model_.link(l).num_dof;
    markers += link_weighted_markers_[l];
  }
  return 3 * markers > dof;
}

}  // namespace mc
