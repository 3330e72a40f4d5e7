#include "pipeline/subject/subject_links_only.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include "core/kinematics/kinematics.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "core/util/statistics.h"
#include "pipeline/labeling/label.h"

namespace mc {

LinksOnlyMarkers FindLinksOnlyMarkers(const SubjectTemplate& subject_template,
                                      const std::vector<char>& labeled) {
  const Model& model = subject_template.model;
  LinksOnlyMarkers result;
  // A link is placed by the markers with offsets on it or below it (they move
  // its joint); through a fixed joint, by its parent's.
  std::vector<char> placed(model.num_links(), 0);
  std::vector<std::vector<std::string>> links_only(model.num_links());
  for (int m = 0; m < model.num_markers(); ++m) {
    const Marker& marker = model.marker(m);
    if (marker.weight <= 0) continue;
    if (subject_template.offset_known[m] || (!labeled.empty() && labeled[m])) {
      ++result.markers_with_offsets;
      for (int l = marker.link; l >= 0; l = model.link(l).parent) placed[l] = 1;
    } else {
      result.markers.push_back(m);
      links_only[marker.link].push_back(marker.name);
    }
  }
  for (int l = 0; l < model.num_links(); ++l) {  // parents before children
    const Link& link = model.link(l);
    if (link.parent >= 0 && link.joint.type == JointType::kFixed && placed[link.parent])
      placed[l] = 1;
  }
  for (int l = 0; l < model.num_links(); ++l) {
    if (!links_only[l].empty() && !placed[l])
      result.unplaced_links.emplace_back(model.link(l).name, links_only[l]);
  }
  return result;
}

std::vector<char> LinksOnlyLabeledIn(const SubjectTemplate& subject_template,
                                     const std::vector<TrialMarkers>& labeled_trials,
                                     double min_fraction) {
  if (labeled_trials.empty()) return {};
  const Model& model = subject_template.model;
  std::vector<char> labeled(model.num_markers(), 0);
  for (int m = 0; m < model.num_markers(); ++m) {
    if (subject_template.offset_known[m] || model.marker(m).weight <= 0) continue;
    for (const TrialMarkers& trial : labeled_trials) {
      int64_t count = 0;
      for (int t = 0; t < trial.num_frames; ++t)
        count += std::isfinite(trial.positions(static_cast<int64_t>(t) * trial.num_markers + m, 0));
      labeled[m] = labeled[m] || (count > 0 && count >= min_fraction * trial.num_frames);
    }
  }
  return labeled;
}

void CheckLinksOnlyStart(const SubjectTemplate& subject_template,
                         const std::vector<char>& labeled) {
  const LinksOnlyMarkers found = FindLinksOnlyMarkers(subject_template, labeled);
  const bool with_trials = !labeled.empty();
  const bool too_few = found.markers_with_offsets < kMinMarkersWithOffsets;
  if (found.markers.empty() || (!too_few && found.unplaced_links.empty())) return;
  const int total = found.markers_with_offsets + static_cast<int>(found.markers.size());
  std::string problem = "a calibration from unlabeled points cannot start from this marker set: " +
                        std::to_string(found.markers.size()) + " of its " + std::to_string(total) +
                        " markers give only their link (no offset)" +
                        (with_trials ? " and are not labeled in the --trial labeled trials" : "") +
                        ", and the labeler's start search places only markers with an offset" +
                        (with_trials ? " or labeled in a --trial" : "");
  if (too_few) {
    problem += "; " + std::to_string(found.markers_with_offsets) + " give an offset" +
               (with_trials ? " or are labeled in a --trial" : "") + ", at least " +
               std::to_string(kMinMarkersWithOffsets) + " are needed";
  }
  if (!found.unplaced_links.empty()) {
    problem += with_trials
                   ? "; neither the labeled trials (--trial) nor a marker with an offset "
                     "on these links or below them places them: "
                   : "; no marker with an offset on these links or below them places them: ";
    for (size_t i = 0; i < found.unplaced_links.size(); ++i) {
      const auto& [link, names] = found.unplaced_links[i];
      problem += (i ? ", " : "") + link + " (";
      for (size_t k = 0; k < names.size(); ++k) {
        if (k == 4) {
          problem += " and " + std::to_string(names.size() - 4) + " more";
          break;
        }
        problem += (k ? " " : "") + names[k];
      }
      problem += ")";
    }
  }
  throw InputError(
      subject_template.markers_source.empty() ? "(marker set)" : subject_template.markers_source,
      "markers", problem,
      "give rough offsets (a few cm are enough: the calibration fits them) for the markers on " +
          std::string(found.unplaced_links.empty() ? "enough links" : "those links") +
          " (offset: [x, y, z], metres in the link's frame), or " +
          (with_trials ? "label those markers in a --trial (its labels place them)"
                       : "calibrate from a labeled trial with --trial, which places links-only "
                         "markers from their labels (and can be mixed with --points)"));
}

SubjectTemplate WithoutLinksOnlyMarkers(const SubjectTemplate& subject_template,
                                        const std::vector<char>& labeled) {
  SubjectTemplate out = subject_template;
  for (int m : FindLinksOnlyMarkers(subject_template, labeled).markers) {
    out.model.mutable_marker(m).weight = 0;
    out.offset_known[m] = 1;
  }
  return out;
}

void LinksOnlyFindOptions::Validate() const {
  Require(max_frames >= 1, "LinksOnlyFindOptions", "max_frames", "must be >= 1");
  Require(std::isfinite(cluster_radius_m) && cluster_radius_m > 0, "LinksOnlyFindOptions",
          "cluster_radius_m", "must be > 0");
  Require(min_frame_fraction > 0 && min_frame_fraction <= 1, "LinksOnlyFindOptions",
          "min_frame_fraction", "must be in (0, 1]");
  Require(std::isfinite(reach_m) && reach_m > 0, "LinksOnlyFindOptions", "reach_m", "must be > 0");
}

void DecoyFindOptions::Validate() const {
  search.Validate();
  Require(min_frame_fraction > 0 && min_frame_fraction <= 1, "DecoyFindOptions",
          "min_frame_fraction", "must be in (0, 1]");
  Require(std::isfinite(max_spread_m) && max_spread_m > 0, "DecoyFindOptions", "max_spread_m",
          "must be > 0");
  Require(max_per_link >= 1, "DecoyFindOptions", "max_per_link", "must be >= 1");
}

namespace {

struct Cluster {
  Eigen::Vector3d centre;
  int frames = 0;
  double spread_m = 0;
};

// Clusters of points (in a link's frame, frame[i] ascending), each holding a
// point in at least min_frames frames, densest first, at most max_clusters.
std::vector<Cluster> FindClusters(const std::vector<Eigen::Vector3d>& p,
                                  const std::vector<int>& frame, double radius, int min_frames,
                                  int max_clusters) {
  std::vector<Cluster> clusters;
  std::vector<char> used(p.size(), 0);
  const double r2 = radius * radius;
  // The points within radius of c, the nearest one per frame.
  std::vector<int> members;
  const auto gather = [&](const Eigen::Vector3d& c) {
    members.clear();
    for (size_t j = 0; j < p.size(); ++j) {
      if (used[j] || (p[j] - c).squaredNorm() > r2) continue;
      if (!members.empty() && frame[members.back()] == frame[j]) {
        if ((p[j] - c).squaredNorm() < (p[members.back()] - c).squaredNorm())
          members.back() = static_cast<int>(j);
      } else {
        members.push_back(static_cast<int>(j));
      }
    }
  };
  while (static_cast<int>(clusters.size()) < max_clusters) {
    int best = -1, best_count = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      if (used[i]) continue;
      gather(p[i]);
      if (static_cast<int>(members.size()) > best_count)
        best = static_cast<int>(i), best_count = static_cast<int>(members.size());
    }
    if (best < 0 || best_count < min_frames) break;
    // The centre: the per-axis median of its members, twice (a point at the
    // cluster's edge would bias the first guess).
    Eigen::Vector3d centre = p[best];
    for (int pass = 0; pass < 2; ++pass) {
      gather(centre);
      std::vector<double> axis(members.size());
      for (int k = 0; k < 3; ++k) {
        for (size_t j = 0; j < members.size(); ++j) axis[j] = p[members[j]][k];
        centre[k] = Median(axis, centre[k]);
      }
    }
    gather(centre);
    Cluster cluster;
    cluster.centre = centre;
    cluster.frames = static_cast<int>(members.size());
    double sum = 0;
    for (int j : members) sum += (p[j] - centre).squaredNorm();
    cluster.spread_m = members.empty() ? NAN : std::sqrt(sum / members.size());
    for (size_t j = 0; j < p.size(); ++j)
      if ((p[j] - centre).squaredNorm() <= r2) used[j] = 1;
    if (cluster.frames < min_frames) break;
    clusters.push_back(cluster);
  }
  return clusters;
}

// The frames searched: the poses the confident labels give, spread evenly
// over the frames solved.
std::vector<FrameCandidate> SearchedFrames(const Model& model,
                                           const std::vector<TrialMarkers>& confident,
                                           double min_marker_fraction,
                                           const LinksOnlyFindOptions& options, int threads) {
  std::vector<FrameCandidate> frames =
      SolveFramePoses(model, confident, FramePoseOptions{min_marker_fraction, ""}, threads);
  std::vector<FrameCandidate> searched;
  if (frames.empty()) return searched;
  const size_t step = (frames.size() + options.max_frames - 1) / options.max_frames;
  for (size_t i = 0; i < frames.size(); i += step) searched.push_back(std::move(frames[i]));
  return searched;
}

int MinClusterFrames(const LinksOnlyFindOptions& options, size_t searched) {
  return std::max(2, static_cast<int>(std::ceil(options.min_frame_fraction * searched)));
}

struct LinkPoints {
  std::vector<Eigen::Vector3d> p;  // in the link's frame
  std::vector<int> frame;          // of `searched`, ascending
};

// Per link of `links`: the points of the frames searched (within reach of its
// joint) that no marker holds.
std::map<int, LinkPoints> GatherLinkPoints(const Model& model, const std::set<int>& links,
                                           const std::vector<FrameCandidate>& searched,
                                           const std::vector<const PointsData*>& points,
                                           const std::vector<LabelsData>& labels,
                                           const LinksOnlyFindOptions& options) {
  const int M = model.num_markers();
  KinematicsData data(model);
  std::map<int, LinkPoints> out;
  std::vector<int> holder;
  for (size_t f = 0; f < searched.size(); ++f) {
    const FrameCandidate& c = searched[f];
    const PointsData& trial_points = *points[c.trial];
    const LabelsData& trial_labels = labels[c.trial];
    ForwardKinematics(model, c.q, &data);
    const IndexRange r = trial_points.Points(c.frame);
    holder.assign(r.size(), -1);
    for (int m = 0; m < M; ++m) {
      const int32_t i = trial_labels.point_index[static_cast<int64_t>(c.frame) * M + m];
      if (i >= 0 && i < r.size()) holder[i] = m;
    }
    for (const int link : links) {
      const Eigen::Matrix3d& R = data.world_from_link_rotation[link];
      const Eigen::Vector3d& o = data.link_origin_in_world[link];
      LinkPoints& in_link = out[link];
      for (int64_t i = 0; i < r.size(); ++i) {
        if (holder[i] >= 0) continue;
        const Eigen::Vector3d p = R.transpose() * (trial_points.position[r.begin + i] - o);
        if (p.norm() > options.reach_m) continue;
        in_link.p.push_back(p);
        in_link.frame.push_back(static_cast<int>(f));
      }
    }
  }
  return out;
}

}  // namespace

std::vector<LinksOnlyMarkerResult> FindLinksOnlyMarkerPoints(
    const Model& model, const LinksOnlyMarkers& links_only,
    const std::vector<const PointsData*>& points, const std::vector<LabelsData>& labels,
    const std::vector<TrialMarkers>& confident, double min_marker_fraction,
    const LinksOnlyFindOptions& options, int threads) {
  options.Validate();
  std::vector<LinksOnlyMarkerResult> results;
  std::map<int, std::vector<int>> by_link;  // link -> its links-only markers' results
  std::set<int> links;
  for (int m : links_only.markers) {
    LinksOnlyMarkerResult r;
    r.name = model.marker(m).name;
    r.link = model.link(model.marker(m).link).name;
    by_link[model.marker(m).link].push_back(static_cast<int>(results.size()));
    links.insert(model.marker(m).link);
    results.push_back(r);
  }
  if (results.empty()) return results;
  const std::vector<FrameCandidate> searched =
      SearchedFrames(model, confident, min_marker_fraction, options, threads);
  if (searched.empty()) {
    for (LinksOnlyMarkerResult& r : results) r.reason = "no frame's pose could be solved";
    return results;
  }
  const int min_frames = MinClusterFrames(options, searched.size());
  std::map<int, LinkPoints> gathered =
      GatherLinkPoints(model, links, searched, points, labels, options);
  for (const auto& [link, members] : by_link) {
    const int k = static_cast<int>(members.size());
    const std::vector<Cluster> clusters = FindClusters(gathered[link].p, gathered[link].frame,
                                                       options.cluster_radius_m, min_frames, k + 1);
    char text[300];
    if (k == 1 && clusters.size() == 1) {
      LinksOnlyMarkerResult& r = results[members[0]];
      r.found = true;
      r.offset = clusters[0].centre;
      r.frame_fraction = static_cast<double>(clusters[0].frames) / searched.size();
      r.spread_m = clusters[0].spread_m;
      continue;
    }
    if (clusters.empty()) {
      std::snprintf(text, sizeof(text),
                    "no point that no marker holds moves with %s (within %.0f mm, in %.0f %% of "
                    "%zu frames searched)",
                    model.link(link).name.c_str(), 1e3 * options.cluster_radius_m,
                    100 * options.min_frame_fraction, searched.size());
    } else {
      std::snprintf(text, sizeof(text),
                    "%s%zu points move with %s for its %d links-only marker%s: the marker set "
                    "does not say which is which",
                    static_cast<int>(clusters.size()) > k ? "at least " : "", clusters.size(),
                    model.link(link).name.c_str(), k, k == 1 ? "" : "s");
    }
    for (int i : members) results[i].reason = text;
    if (!options.placeholders) continue;
    for (size_t i = 0; i < std::min(members.size(), clusters.size()); ++i) {
      LinksOnlyMarkerResult& r = results[members[i]];
      r.placeholder = true;
      r.offset = clusters[i].centre;
      r.frame_fraction = static_cast<double>(clusters[i].frames) / searched.size();
      r.spread_m = clusters[i].spread_m;
    }
  }
  return results;
}

void RemoveMarkerLabels(const PointsData& points, const std::vector<int>& markers,
                        LabelsData* labels) {
  if (markers.empty()) return;
  for (int64_t t = 0; t < labels->num_frames; ++t) {
    for (int m : markers) {
      const int64_t slot = labels->Slot(t, m);
      labels->point_index[slot] = -1;
      labels->confidence[slot] = NAN;
      labels->flags[slot] = 0;
      for (int k = 0; k < 3; ++k) labels->position[3 * slot + k] = NAN;
    }
  }
  CollectUnlabeledPoints(points, labels);
}

std::vector<DecoyResult> FindDecoys(const Model& model, const std::vector<TrialMarkers>& trials,
                                    const std::vector<const LabelsData*>& labels,
                                    double min_marker_fraction,
                                    const DecoyFindOptions& decoy_options, int threads) {
  decoy_options.Validate();
  LinksOnlyFindOptions options = decoy_options.search;
  options.min_frame_fraction = decoy_options.min_frame_fraction;
  MC_CHECK(trials.size() == labels.size());
  std::vector<DecoyResult> decoys;
  const std::vector<FrameCandidate> searched =
      SearchedFrames(model, trials, min_marker_fraction, options, threads);
  if (searched.empty()) return decoys;
  std::set<int> links;  // links with a weighted marker (their poses are known)
  for (const Marker& marker : model.markers())
    if (marker.weight > 0) links.insert(marker.link);
  // A labeled trial's unlabeled points, in each link's frame.
  KinematicsData data(model);
  std::map<int, LinkPoints> gathered;
  for (size_t f = 0; f < searched.size(); ++f) {
    const FrameCandidate& c = searched[f];
    const LabelsData& trial = *labels[c.trial];
    ForwardKinematics(model, c.q, &data);
    const IndexRange r = trial.Unlabeled(c.frame);
    for (const int link : links) {
      const Eigen::Matrix3d& R = data.world_from_link_rotation[link];
      const Eigen::Vector3d& o = data.link_origin_in_world[link];
      LinkPoints& in_link = gathered[link];
      for (int64_t i = r.begin; i < r.end; ++i) {
        const Eigen::Vector3d p = R.transpose() * (trial.unlabeled_position[i] - o);
        if (p.norm() > options.reach_m) continue;
        in_link.p.push_back(p);
        in_link.frame.push_back(static_cast<int>(f));
      }
    }
  }
  const int min_frames = MinClusterFrames(options, searched.size());
  for (const auto& [link, in_link] : gathered) {
    int on_link = 0;
    // Loose clusters (other links' points passing by) are searched too and
    // skipped, so more than max_per_link.
    for (const Cluster& cluster : FindClusters(in_link.p, in_link.frame, options.cluster_radius_m,
                                               min_frames, 4 * decoy_options.max_per_link)) {
      if (!(cluster.spread_m <= decoy_options.max_spread_m)) continue;
      if (on_link == decoy_options.max_per_link) break;
      // Near one of the link's markers, a cluster is a point of its own
      // only where both are there at once; a marker's own point left
      // unlabeled a while (a broken trajectory) is there when its label is
      // not, and a decoy would take the marker's points.
      bool own_point = false;
      for (int m = 0; m < model.num_markers(); ++m) {
        const Marker& marker = model.marker(m);
        if (marker.link != link ||
            (marker.marker_in_link - cluster.centre).norm() >= options.cluster_radius_m) {
          continue;
        }
        std::vector<char> with_marker(searched.size(), 0), in_cluster(searched.size(), 0);
        for (size_t i = 0; i < in_link.p.size(); ++i) {
          if ((in_link.p[i] - cluster.centre).norm() <= options.cluster_radius_m)
            in_cluster[in_link.frame[i]] = 1;
        }
        int together = 0, alone = 0;
        for (size_t f = 0; f < searched.size(); ++f) {
          if (!in_cluster[f]) continue;
          const FrameCandidate& c = searched[f];
          const bool labeled = trials[c.trial].Frame(c.frame).row(m).allFinite();
          (labeled ? together : alone) += 1;
        }
        own_point |= together < alone;
      }
      if (own_point) continue;
      DecoyResult decoy;
      decoy.decoy.name = "decoy" + std::to_string(decoys.size() + 1);
      decoy.decoy.link = link;
      decoy.decoy.marker_in_link = cluster.centre;
      decoy.decoy.weight = 0;
      decoy.link = model.link(link).name;
      decoy.frame_fraction = static_cast<double>(cluster.frames) / searched.size();
      decoy.spread_m = cluster.spread_m;
      decoys.push_back(decoy);
      ++on_link;
    }
  }
  return decoys;
}

}  // namespace mc
