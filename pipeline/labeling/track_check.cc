#include "pipeline/labeling/track_check.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/util/options_check.h"
#include "formats/stage/labels_file.h"

namespace mc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct OpenTrack {
  int id = 0;
  int64_t last_frame = 0;
  Eigen::Vector3d last, step = Eigen::Vector3d::Zero();
  bool has_step = false;
};

// Links the points into tracks; returns the track of every point (global
// index), and the number of tracks.
std::vector<int32_t> LinkTracks(const PointsData& points, const TrackCheckOptions& options,
                                int* num_tracks) {
  const int64_t T = points.num_frames();
  std::vector<int32_t> track_of_point(points.num_points(), -1);
  std::vector<OpenTrack> open, still_open;
  std::vector<Eigen::Vector3d> predicted;
  std::vector<double> gate, best_d, second_d, point_best_d, point_second_d;
  std::vector<int> best_p, point_best_k;
  std::vector<char> linked, track_linked;
  int next_id = 0;
  for (int64_t t = 0; t < T; ++t) {
    const IndexRange range = points.Points(t);
    const int n = static_cast<int>(range.size());
    const Eigen::Vector3d* x = points.position.data() + range.begin;
    // Tracks that can still take a point.
    still_open.clear();
    for (const OpenTrack& k : open) {
      if (t - k.last_frame <= options.max_bridge_frames + 1) still_open.push_back(k);
    }
    open.swap(still_open);
    const int K = static_cast<int>(open.size());
    predicted.resize(K), gate.resize(K);
    for (int k = 0; k < K; ++k) {
      const double gap = static_cast<double>(t - open[k].last_frame);
      predicted[k] = open[k].last + gap * open[k].step;
      gate[k] = open[k].has_step ? gap * options.link_gate_m +
                                       options.link_speed_fraction * gap * open[k].step.norm()
                                 : options.first_step_m;
    }
    // Rounds until nothing more links: a point a track took unambiguously
    // is no rival for the other tracks in the next round, nor that track
    // for the other points. A marker's new track has no velocity for its
    // first step, so a point the marker's whole step away is its nearest;
    // a foreign trajectory beside it (pycgm's movement trial: a wider
    // marker set's forefoot point 39-68 mm from a toe or heel, its own
    // track predicted within a millimetre) was within link_ratio of that
    // step, and the marker's own points stayed one-frame tracks that no
    // rule below could see, while the foreign track voted for the marker.
    linked.assign(n, 0);
    track_linked.assign(K, 0);
    for (bool again = true; again;) {
      again = false;
      best_d.assign(K, kInf), second_d.assign(K, kInf), best_p.assign(K, -1);
      point_best_d.assign(n, kInf), point_second_d.assign(n, kInf), point_best_k.assign(n, -1);
      for (int k = 0; k < K; ++k) {
        if (track_linked[k]) continue;
        for (int p = 0; p < n; ++p) {
          if (linked[p]) continue;
          const double d = (x[p] - predicted[k]).norm();
          if (d < best_d[k]) {
            second_d[k] = best_d[k], best_d[k] = d, best_p[k] = p;
          } else if (d < second_d[k]) {
            second_d[k] = d;
          }
          if (d < point_best_d[p]) {
            point_second_d[p] = point_best_d[p], point_best_d[p] = d, point_best_k[p] = k;
          } else if (d < point_second_d[p]) {
            point_second_d[p] = d;
          }
        }
      }
      for (int k = 0; k < K; ++k) {
        const int p = best_p[k];
        if (track_linked[k] || p < 0 || point_best_k[p] != k || best_d[k] > gate[k]) continue;
        const double d = std::max(best_d[k], 1e-4);
        if (second_d[k] < options.link_ratio * d || point_second_d[p] < options.link_ratio * d) {
          continue;
        }
        linked[p] = 1, track_linked[k] = 1, again = true;
        track_of_point[range.begin + p] = open[k].id;
        const double gap = static_cast<double>(t - open[k].last_frame);
        open[k].step = (x[p] - open[k].last) / gap;
        open[k].has_step = true;
        open[k].last = x[p];
        open[k].last_frame = t;
      }
    }
    for (int p = 0; p < n; ++p) {
      if (linked[p]) continue;
      OpenTrack k;
      k.id = next_id++;
      k.last_frame = t;
      k.last = x[p];
      track_of_point[range.begin + p] = k.id;
      open.push_back(k);
    }
  }
  *num_tracks = next_id;
  return track_of_point;
}

struct Desire {
  int64_t frame;
  int32_t point;  // within the frame
  int marker;     // -1: not changed
  float confidence;
  bool far = false;  // from its marker at the tracking pose
  // Kept only when the marker holding the point now is given another.
  bool needs_holder_moved = false;
  // The track's marker holds under half its frames.
  bool weak = false;
  int track = -1;  // the track that wants the change
  // The link's rigid geometry chose it over the other tracks that want the
  // marker and over the point the marker holds.
  bool rigid = false;
};

}  // namespace

void TrackCheckOptions::Validate() const {
  auto positive = [](double v) { return v > 0 && std::isfinite(v); };
  Require(positive(link_gate_m), "TrackCheckOptions", "link_gate_m", "must be > 0");
  Require(link_speed_fraction >= 0 && std::isfinite(link_speed_fraction), "TrackCheckOptions",
          "link_speed_fraction", "must be >= 0");
  Require(positive(first_step_m), "TrackCheckOptions", "first_step_m", "must be > 0");
  Require(link_ratio >= 1 && std::isfinite(link_ratio), "TrackCheckOptions", "link_ratio",
          "must be >= 1");
  Require(max_bridge_frames >= 0, "TrackCheckOptions", "max_bridge_frames", "must be >= 0");
  Require(min_votes >= 1, "TrackCheckOptions", "min_votes", "must be >= 1");
  Require(majority_ratio >= 1 && std::isfinite(majority_ratio), "TrackCheckOptions",
          "majority_ratio", "must be >= 1");
  Require(max_exchange_frames >= 0, "TrackCheckOptions", "max_exchange_frames", "must be >= 0");
  Require(positive(model_gate_m), "TrackCheckOptions", "model_gate_m", "must be > 0");
  Require(rigid_window_frames >= 0, "TrackCheckOptions", "rigid_window_frames", "must be >= 0");
  Require(rigid_min_frames >= 1, "TrackCheckOptions", "rigid_min_frames", "must be >= 1");
  Require(rigid_ratio >= 1 && std::isfinite(rigid_ratio), "TrackCheckOptions", "rigid_ratio",
          "must be >= 1");
  Require(rigid_margin_m >= 0 && std::isfinite(rigid_margin_m), "TrackCheckOptions",
          "rigid_margin_m", "must be >= 0");
  Require(max_rounds >= 1, "TrackCheckOptions", "max_rounds", "must be >= 1");
}

namespace {

// One round of the check: the tracks' votes on the labels as they are, and
// the changes they ask for; frames changed are marked in `touched`. Returns
// whether any label changed.
bool CheckRound(const Model& model, const PointsData& points, const TrackCheckOptions& options,
                const MarkerIkOptions& ik, const std::vector<int32_t>& track_of_point,
                int num_tracks, bool count_tracks,
                const std::vector<int32_t>& passes_point_of_marker, TrialLabels* labels,
                std::vector<uint8_t>* touched_frames, TrackCheckSummary* summary_out) {
  TrackCheckSummary& summary = *summary_out;
  const int64_t T = labels->num_frames();
  const int M = model.num_markers();
  const int64_t N = points.num_points();
  std::vector<uint8_t>& touched = *touched_frames;
  bool any_changed = false;

  // The marker holding each point, and each point's frame.
  std::vector<int32_t> marker_of_point(N, -1);
  // The votes: the labels the passes gave and the rounds before kept (a
  // label a round gave is no vote: a track that filled its marker's frames
  // would otherwise vote the more for it in the next round).
  std::vector<int32_t> voter_of_point(N, -1);
  std::vector<int32_t> frame_of_point(N, 0);
  for (int64_t t = 0; t < T; ++t) {
    const IndexRange range = points.Points(t);
    for (int64_t g = range.begin; g < range.end; ++g) frame_of_point[g] = static_cast<int32_t>(t);
    if (!labels->tracked[t]) continue;
    for (int m = 0; m < M; ++m) {
      const int32_t p = labels->point_of_marker[t * M + m];
      if (p >= 0) marker_of_point[range.begin + p] = m;
      if (p >= 0 && passes_point_of_marker[t * M + m] == p) voter_of_point[range.begin + p] = m;
    }
  }
  // The points of each track in frame order (a counting sort).
  std::vector<int64_t> first(num_tracks + 1, 0);
  for (int64_t g = 0; g < N; ++g) ++first[track_of_point[g] + 1];
  for (int k = 0; k < num_tracks; ++k) first[k + 1] += first[k];
  std::vector<int64_t> members(N), fill(first.begin(), first.end() - 1);
  for (int64_t g = 0; g < N; ++g) members[fill[track_of_point[g]]++] = g;

  std::vector<Desire> desires;
  std::vector<int> majority(num_tracks, -1);       // per track: its marker, -1 none
  std::vector<int> majority_votes(num_tracks, 0);  // the frames that marker holds
  std::vector<std::pair<int, int>> votes;          // marker, frames
  for (int k = 0; k < num_tracks; ++k) {
    const int64_t* begin = &members[first[k]];
    const int64_t length = first[k + 1] - first[k];
    if (length < 2) continue;
    if (count_tracks) ++summary.tracks;
    votes.clear();
    int labeled = 0;
    for (int64_t i = 0; i < length; ++i) {
      const int m = voter_of_point[begin[i]];
      if (m < 0) continue;
      ++labeled;
      auto v =
          std::find_if(votes.begin(), votes.end(), [m](const auto& e) { return e.first == m; });
      if (v == votes.end()) {
        votes.emplace_back(m, 1);
      } else {
        ++v->second;
      }
    }
    if (votes.empty()) continue;
    std::sort(votes.begin(), votes.end(),
              [](const auto& a, const auto& b) { return a.second > b.second; });
    const int a = votes[0].first;
    const int a_votes = votes[0].second;
    const int others = labeled - a_votes;
    if (a_votes < options.min_votes || a_votes < options.majority_ratio * others) continue;
    majority[k] = a;
    majority_votes[k] = a_votes;
    if (others == 0 && labeled == length) continue;  // nothing to change
    const float confidence = static_cast<float>(a_votes) / static_cast<float>(labeled);
    // Runs of entries not labeled a: unlabeled entries are given a, a run
    // holding another marker up to max_exchange_frames long (also at the
    // track's ends: a limb back from hiding labeled wrong at first).
    int64_t i = 0;
    while (i < length) {
      if (marker_of_point[begin[i]] == a) {
        ++i;
        continue;
      }
      // How many of the run's entries another marker holds: the unlabeled
      // entries between them do not count (btk_shoulder seed 4: RWRA
      // dropped for 57 frames, RFIN on its point in 5 of them, one or two
      // at a time, is five short exchanges and 52 frames to fill, not a
      // 57-frame exchange).
      int64_t j = i, frames = 0;
      while (j < length && marker_of_point[begin[j]] != a) {
        frames += marker_of_point[begin[j]] >= 0 ? 1 : 0;
        ++j;
      }
      const bool other = frames > 0;
      // A run at the track's start or end may be a wrong link as well (a
      // hand passing the hip while the hip's point is hidden): there the
      // marker holding the point must have a point of its own track.
      const bool bounded = i > 0 && j < length;
      if (!other || frames <= options.max_exchange_frames) {
        for (int64_t e = i; e < j; ++e) {
          const int64_t g = begin[e];
          const int64_t t = frame_of_point[g];
          if (!labels->tracked[t]) continue;
          desires.push_back({t, static_cast<int32_t>(g - points.Points(t).begin), a, confidence,
                             false, other && !bounded, 2 * a_votes < length, k});
        }
      }
      i = j;
    }
  }
  if (desires.empty()) return false;
  std::sort(desires.begin(), desires.end(), [](const Desire& x, const Desire& y) {
    return x.frame != y.frame ? x.frame < y.frame : x.marker < y.marker;
  });

  // The calibrated distances from each marker to the other markers of its
  // link (rigid whatever the pose).
  std::vector<std::vector<std::pair<int, double>>> same_link(M);
  for (int m = 0; m < M; ++m) {
    for (int o = 0; o < M; ++o) {
      if (o == m || model.marker(o).link != model.marker(m).link) continue;
      same_link[m].emplace_back(
          o, (model.marker(o).marker_in_link - model.marker(m).marker_in_link).norm());
    }
  }
  // The point of track k in frame t (global index), -1 without one.
  auto point_of_track = [&](int k, int64_t t) -> int64_t {
    const int64_t* begin = members.data() + first[k];
    const int64_t* end = members.data() + first[k + 1];
    const int64_t* it = std::lower_bound(
        begin, end, t, [&](int64_t g, int64_t frame) { return frame_of_point[g] < frame; });
    return it != end && frame_of_point[*it] == t ? *it : -1;
  };
  // How well track k's points keep marker m's calibrated distances to the
  // other labeled markers of its link over the window about frame t: the
  // mean absolute error (m), infinite with fewer than rigid_min_frames
  // frames to judge.
  auto rigid_misfit = [&](int k, int m, int64_t t) {
    double sum = 0;
    int pairs = 0, frames = 0;
    const int64_t w = options.rigid_window_frames;
    for (int64_t u = std::max<int64_t>(0, t - w); u <= std::min(T - 1, t + w); ++u) {
      if (!labels->tracked[u]) continue;
      const int64_t g = point_of_track(k, u);
      if (g < 0) continue;
      bool any = false;
      for (const auto& [o, distance] : same_link[m]) {
        const int32_t p = labels->point_of_marker[u * M + o];
        if (p < 0 || points.Points(u).begin + p == g) continue;
        sum += std::abs((points.position[g] - points.position[points.Points(u).begin + p]).norm() -
                        distance);
        ++pairs, any = true;
      }
      frames += any ? 1 : 0;
    }
    return frames >= options.rigid_min_frames ? sum / pairs : kInf;
  };

  // The end of frame t's run of desires for desires[d0]'s marker (they are
  // sorted by frame, then marker).
  auto run_end = [&](size_t d0, size_t j) {
    size_t d1 = d0;
    while (d1 < j && desires[d1].marker == desires[d0].marker) ++d1;
    return d1;
  };
  // The track of the point marker m holds in frame t (-1: none); `wanted`:
  // that track's majority is m.
  auto held_track_of = [&](int m, int64_t t, bool* wanted) {
    const int32_t held = labels->point_of_marker[t * M + m];
    const int k = held >= 0 ? track_of_point[points.Points(t).begin + held] : -1;
    *wanted = k >= 0 && majority[k] == m;
    return k;
  };
  // A labeling of a link whose markers are contested together: per marker,
  // its track, the contested markers first (`contested` of them), then the
  // link's other labeled markers. Its misfit: the mean absolute error of
  // the calibrated distances of the pairs with a contested marker over the
  // window about frame t, every marker on its track's points (not on the
  // frames' labels, which may follow either labeling); infinite with fewer
  // than rigid_min_frames frames to judge.
  auto cluster_misfit = [&](const std::vector<std::pair<int, int>>& labeling, size_t contested,
                            int64_t t) {
    double sum = 0;
    int pairs = 0, frames = 0;
    const int64_t w = options.rigid_window_frames;
    for (int64_t u = std::max<int64_t>(0, t - w); u <= std::min(T - 1, t + w); ++u) {
      if (!labels->tracked[u]) continue;
      bool any = false;
      for (size_t a = 0; a < contested; ++a) {
        const int64_t ga = point_of_track(labeling[a].second, u);
        if (ga < 0) continue;
        const auto& partners = same_link[labeling[a].first];
        for (size_t b = a + 1; b < labeling.size(); ++b) {
          const int mb = labeling[b].first;
          const auto partner = std::find_if(partners.begin(), partners.end(),
                                            [mb](const auto& e) { return e.first == mb; });
          const int64_t gb = point_of_track(labeling[b].second, u);
          if (gb < 0 || gb == ga) continue;
          sum += std::abs((points.position[ga] - points.position[gb]).norm() - partner->second);
          ++pairs, any = true;
        }
      }
      frames += any ? 1 : 0;
    }
    return frames >= options.rigid_min_frames ? sum / pairs : kInf;
  };
  // Markers of one link contested together (several of them each wanted
  // by two tracks or more, the held point's among them) are decided as one
  // cluster: every labeling of the link that puts each contested marker on
  // one of its candidate tracks is carried over the window, and a marker is
  // given its track in the labeling whose points keep the link's calibrated
  // distances best when every labeling with another track for it keeps them
  // clearly worse (pycgm's movement trial, seed 2: a foot put on the wider
  // marker set's points as a whole, heel and toe 41-53 mm off, each 12 mm
  // short of the heel-toe distance with the other wrong one, so neither
  // alone is clearly wrong by the labels beside it; a marker between two
  // near-equal candidates, a heel and its near-copy, stays undecided while
  // the link's other marker is decided). Its decisions mark cluster_decided.
  constexpr size_t kHeld = std::numeric_limits<size_t>::max();
  constexpr int kMaxLabelings = 64;
  struct Contested {
    int marker;
    std::vector<std::pair<int, size_t>> candidates;  // track, desire (kHeld: the held point)
  };
  std::vector<uint8_t> cluster_decided(M, 0);
  std::vector<Contested> contested, cluster;
  std::vector<std::pair<int, int>> labeling;  // marker, track
  std::vector<double> misfits;
  auto DecideContestedClusters = [&](size_t i, size_t j, int64_t t) {
    std::fill(cluster_decided.begin(), cluster_decided.end(), 0);
    const IndexRange range = points.Points(t);
    const int32_t* point_of_marker = &labels->point_of_marker[t * M];
    contested.clear();
    for (size_t d0 = i; d0 < j;) {
      const int m = desires[d0].marker;
      const size_t d1 = run_end(d0, j);
      bool held_wanted = false;
      const int held_track = held_track_of(m, t, &held_wanted);
      if (!same_link[m].empty() && d1 - d0 + (held_wanted ? 1 : 0) >= 2) {
        Contested c{m, {}};
        for (size_t d = d0; d < d1; ++d) c.candidates.emplace_back(desires[d].track, d);
        if (held_wanted) c.candidates.emplace_back(held_track, kHeld);
        contested.push_back(std::move(c));
      }
      d0 = d1;
    }
    for (size_t c = 0; c < contested.size(); ++c) {
      const int link = model.marker(contested[c].marker).link;
      bool seen = false;
      cluster.clear();
      for (size_t e = 0; e < contested.size(); ++e) {
        if (model.marker(contested[e].marker).link != link) continue;
        seen = seen || e < c;
        cluster.push_back(contested[e]);
      }
      if (seen || cluster.size() < 2) continue;
      int labelings = 1;
      for (const Contested& e : cluster) {
        labelings *= static_cast<int>(e.candidates.size());
        if (labelings > kMaxLabelings) break;
      }
      if (labelings > kMaxLabelings) continue;
      // The link's other labeled markers stay on their points' tracks.
      labeling.clear();
      for (const Contested& e : cluster) labeling.emplace_back(e.marker, -1);
      for (int o = 0; o < M; ++o) {
        if (model.marker(o).link != link || point_of_marker[o] < 0) continue;
        if (std::any_of(cluster.begin(), cluster.end(),
                        [o](const Contested& e) { return e.marker == o; }))
          continue;
        labeling.emplace_back(o, track_of_point[range.begin + point_of_marker[o]]);
      }
      // Labeling l puts marker e on candidate (l / stride_e) % size_e.
      misfits.assign(labelings, kInf);
      int best = 0;
      for (int l = 0; l < labelings; ++l) {
        int rest = l;
        for (size_t e = 0; e < cluster.size(); ++e) {
          const int n = static_cast<int>(cluster[e].candidates.size());
          labeling[e].second = cluster[e].candidates[rest % n].first;
          rest /= n;
        }
        // A track gives one marker at most.
        bool shared = false;
        for (size_t a = 0; a < labeling.size() && !shared; ++a) {
          for (size_t b = a + 1; b < labeling.size() && !shared; ++b)
            shared = labeling[a].second == labeling[b].second;
        }
        misfits[l] = shared ? kInf : cluster_misfit(labeling, cluster.size(), t);
        if (misfits[l] < misfits[best]) best = l;
      }
      if (!std::isfinite(misfits[best])) continue;
      int stride = 1;
      for (const Contested& e : cluster) {
        const int n = static_cast<int>(e.candidates.size());
        const int chosen = (best / stride) % n;
        double runner_up = kInf;
        for (int l = 0; l < labelings; ++l) {
          if ((l / stride) % n != chosen) runner_up = std::min(runner_up, misfits[l]);
        }
        stride *= n;
        if (runner_up < options.rigid_ratio * misfits[best] + options.rigid_margin_m) continue;
        // As for one marker: the geometry alone does not give a marker to a
        // track that holds it far less often than another candidate.
        int most_votes = 0;
        for (const auto& [k, d] : e.candidates)
          most_votes = std::max(most_votes, majority_votes[k]);
        if (options.majority_ratio * majority_votes[e.candidates[chosen].first] < most_votes)
          continue;
        cluster_decided[e.marker] = 1;
        ++summary.cluster_decided;
        for (const auto& [k, d] : e.candidates) {
          if (d == kHeld) continue;
          if (d == e.candidates[chosen].second) {
            desires[d].rigid = true;
          } else {
            desires[d].marker = -1;
          }
        }
      }
    }
  };
  KinematicsData fk(model);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary solved;
  MarkerPositions targets(M, 3);
  Eigen::VectorXd q(labels->dof);
  std::vector<uint8_t> desired(M, 0);
  std::vector<int32_t> tentative(M);
  for (size_t i = 0; i < desires.size();) {
    const int64_t t = desires[i].frame;
    size_t j = i;
    while (j < desires.size() && desires[j].frame == t) ++j;
    const IndexRange range = points.Points(t);
    int32_t* point_of_marker = &labels->point_of_marker[t * M];
    uint8_t* flags = &labels->flags[t * M];
    float* confidence = &labels->confidence[t * M];
    q = Eigen::Map<const Eigen::VectorXd>(&labels->q[t * labels->dof], labels->dof);
    // A marker two tracks want (two that would give it a point, or one and
    // the track of the point it holds): the one whose points keep the
    // link's rigid distances clearly best gets it (pycgm's movement trial:
    // a toe on a foreign trajectory 40 mm away, 17 mm short of the model's
    // heel-toe distance, while its own track, 240 of 307 frames, and three
    // such foreign ones, 7-39, all want it); where none does, the rules
    // below.
    DecideContestedClusters(i, j, t);
    for (size_t d0 = i; d0 < j;) {
      const int m = desires[d0].marker;
      const size_t d1 = run_end(d0, j);
      if (m < 0) {  // dropped by the cluster judgement
        d0 = d1;
        continue;
      }
      bool held_wanted = false;
      const int held_track = held_track_of(m, t, &held_wanted);
      if (!same_link[m].empty() && !cluster_decided[m] && d1 - d0 + (held_wanted ? 1 : 0) >= 2) {
        // Candidates: the wanting tracks, then the held point's.
        double best = kInf, second = kInf;
        size_t winner = d1;  // d1: the held point
        int most_votes = 0, other_votes = 0;
        for (size_t d = d0; d <= d1; ++d) {
          if (d == d1 && !held_wanted) break;
          const int k = d < d1 ? desires[d].track : held_track;
          const double misfit = rigid_misfit(k, m, t);
          most_votes = std::max(most_votes, majority_votes[k]);
          if (misfit < best) {
            second = best, best = misfit, winner = d;
          } else if (misfit < second) {
            second = misfit;
          }
        }
        for (size_t d = d0; d <= d1; ++d) {
          if (d == d1 && !held_wanted) break;
          if (d == winner) continue;
          other_votes =
              std::max(other_votes, majority_votes[d < d1 ? desires[d].track : held_track]);
        }
        // A track that holds the marker far less often than another is
        // not made its track by the geometry alone: a skin marker drifts
        // from its calibrated distances (pycgm's RTHI, 15 mm from its
        // distance to RKNE for 10 frames, its own track held in 279 of 307
        // frames) where a foreign point may keep them.
        const int winner_votes = majority_votes[winner < d1 ? desires[winner].track : held_track];
        // Where the geometry alone does not decide, the track it fits best
        // still gets the marker when that track also holds it
        // majority_ratio times as often as every other candidate does: the
        // two cues agree (pycgm's movement trial, seeds 3 and 4: the toe's
        // own track, 268-277 votes, 8.1-8.4 mm mean error, against three
        // foreign trajectories on the forefoot, 12-23 votes, the nearest
        // 11.2 mm, short of the geometric margin). The heels' near-copies,
        // which the geometry does not tell apart, stay as they were there.
        const bool by_geometry = second >= options.rigid_ratio * best + options.rigid_margin_m &&
                                 options.majority_ratio * winner_votes >= most_votes;
        const bool by_votes = winner_votes >= options.majority_ratio * other_votes;
        if (std::isfinite(best) && (by_geometry || by_votes)) {
          for (size_t d = d0; d < d1; ++d) {
            desires[d].rigid = d == winner;
            if (d != winner) desires[d].marker = -1;
          }
          ++summary.rigid_decided;
        }
      }
      d0 = d1;
    }
    // A marker two tracks want, here or with the point it holds (a track
    // that follows a marker closely, as a C3D's own unlabeled trajectories
    // may, votes like the marker's own): not changed.
    for (size_t d = i; d < j; ++d) {
      const int m = desires[d].marker;
      if (m < 0 || desires[d].rigid) continue;
      const bool twice =
          (d > i && desires[d - 1].marker == m) || (d + 1 < j && desires[d + 1].marker == m);
      // The point the marker holds has a track that votes for it too: kept,
      // unless the wanting track holds the marker majority_ratio times as
      // often (the tracker put a toe on a foreign neighbour for a few frames
      // of its 300-frame track, while the toe's own track holds it in 280).
      bool held_wanted = false;
      const int held_track = held_track_of(m, t, &held_wanted);
      const bool kept = held_wanted && majority_votes[desires[d].track] <
                                           options.majority_ratio * majority_votes[held_track];
      if (twice || kept) desires[d].far = true;  // marks it, below
    }
    for (size_t d = i; d < j; ++d) {
      if (desires[d].far) desires[d].marker = -1;
    }
    // Marks the markers given a point; drops the changes that need their
    // point's holder moved where it is not; whether any was dropped.
    auto mark_desired = [&]() {
      bool dropped = false, again = true;
      while (again) {
        again = false;
        std::fill(desired.begin(), desired.end(), 0);
        for (size_t d = i; d < j; ++d) {
          if (desires[d].marker >= 0) desired[desires[d].marker] = 1;
        }
        for (size_t d = i; d < j; ++d) {
          Desire& desire = desires[d];
          if (desire.marker < 0 || !desire.needs_holder_moved) continue;
          for (int m = 0; m < M; ++m) {
            if (point_of_marker[m] == desire.point && m != desire.marker && !desired[m]) {
              desire.marker = -1;
              dropped = again = true;
            }
          }
        }
      }
      return dropped;
    };
    mark_desired();
    // The new labels lie within model_gate_m of their markers at the
    // frame's tracking pose; where one does not (the pose followed the
    // wrong labels: an arm bent to put the wrist on the elbow's point), at
    // the pose solved on the frame's labels with the changes, else those
    // are not made.
    auto far_from = [&](const KinematicsData& at, const Desire& desire) {
      return (points.position[range.begin + desire.point] - at.marker_in_world[desire.marker])
                 .norm() > options.model_gate_m;
    };
    ForwardKinematics(model, q, &fk);
    // A track its marker holds in under half its frames does not move the
    // marker from a point to a free point that lies farther from it at the
    // tracking pose: a track that follows one of the subject's markers the
    // model lacks (pycgm's movement trial: Vicon's own unlabeled
    // trajectories on the foot, 55-60 mm from the heel), held by the
    // marker for a few frames, would otherwise pull it off its own point.
    // (A marker's own track, held in most frames, still does: an arm back
    // from hiding, its marker on a wrong point the stale pose fits.)
    for (size_t d = i; d < j; ++d) {
      Desire& desire = desires[d];
      const int m = desire.marker;
      if (m < 0 || !desire.weak || desire.rigid || point_of_marker[m] < 0 ||
          point_of_marker[m] == desire.point)
        continue;
      if (std::find(point_of_marker, point_of_marker + M, desire.point) != point_of_marker + M)
        continue;
      const Eigen::Vector3d& at = fk.marker_in_world[m];
      if ((points.position[range.begin + desire.point] - at).norm() >
          (points.position[range.begin + point_of_marker[m]] - at).norm())
        desire.marker = -1;
    }
    mark_desired();
    bool any_far = false;
    for (size_t d = i; d < j; ++d) {
      Desire& desire = desires[d];
      desire.far = desire.marker >= 0 && far_from(fk, desire);
      any_far = any_far || desire.far;
    }
    bool solved_far = false;
    if (any_far) {
      std::copy_n(point_of_marker, M, tentative.begin());
      for (size_t d = i; d < j; ++d) {
        if (desires[d].marker < 0) continue;
        for (int m = 0; m < M; ++m) {
          if (tentative[m] == desires[d].point) tentative[m] = -1;
        }
      }
      for (size_t d = i; d < j; ++d) {
        if (desires[d].marker >= 0) tentative[desires[d].marker] = desires[d].point;
      }
      for (int m = 0; m < M; ++m) {
        if (tentative[m] >= 0) {
          targets.row(m) = points.position[range.begin + tentative[m]].transpose();
        } else {
          targets.row(m).setConstant(std::numeric_limits<double>::quiet_NaN());
        }
      }
      // From the frame's tracking pose, else from the frame before's (the
      // frame's pose may have followed the wrong labels into a limb turned
      // where the solve from it stays: nick_squat's left forearm, its
      // labels a frame before right).
      for (int start = 0; start < 2 && !solved_far; ++start) {
        if (start == 1) {
          if (t == 0 || !labels->tracked[t - 1]) break;
          q = Eigen::Map<const Eigen::VectorXd>(&labels->q[(t - 1) * labels->dof], labels->dof);
        }
        SolveMarkerIk(model, ik, targets, &q, &workspace, &solved);
        solved_far = solved.IsSolutionUsable();
        for (size_t d = i; d < j && solved_far; ++d) {
          if (desires[d].far) solved_far = !far_from(workspace.kinematics(), desires[d]);
        }
      }
      if (!solved_far) {
        for (size_t d = i; d < j; ++d) {
          if (desires[d].far) desires[d].marker = -1;
        }
      }
    }
    if (mark_desired()) solved_far = false;  // solved with changes not made
    bool changed = false;
    for (size_t d = i; d < j; ++d) {
      const Desire& desire = desires[d];
      if (desire.marker < 0 || point_of_marker[desire.marker] == desire.point) continue;
      int holder = -1;
      for (int m = 0; m < M; ++m) {
        if (point_of_marker[m] == desire.point) holder = m;
      }
      if (holder >= 0 && !desired[holder]) {
        point_of_marker[holder] = -1;
        flags[holder] = 0;
        confidence[holder] = NAN;
        ++summary.removed;
      }
      if (point_of_marker[desire.marker] < 0 && holder < 0) {
        ++summary.added;
      } else {
        ++summary.exchanged;
      }
      point_of_marker[desire.marker] = desire.point;
      flags[desire.marker] = kLabelMeasured | (holder >= 0 ? kLabelRelabeled : 0);
      confidence[desire.marker] = desire.confidence;
      changed = true;
    }
    if (changed && solved_far) {
      // The pose the changes were judged at is the frame's tracking pose now.
      std::copy_n(q.data(), labels->dof, &labels->q[t * labels->dof]);
      labels->rms_residual_m[t] = static_cast<float>(solved.rms_residual_m);
    }
    if (changed) touched[t] = 1, any_changed = true;
    i = j;
  }
  return any_changed;
}

}  // namespace

TrackCheckSummary CheckAlongPointTracks(const Model& model, const PointsData& points,
                                        const TrackCheckOptions& options, const MarkerIkOptions& ik,
                                        TrialLabels* labels) {
  TrackCheckSummary summary;
  int num_tracks = 0;
  const std::vector<int32_t> track_of_point = LinkTracks(points, options, &num_tracks);
  // A round's changes may undo what split a track's votes (a marker moved
  // back to its own track), so the votes are counted again, on the passes'
  // labels the rounds kept, until a round changes nothing (nick_squat seed 5: RFSH on RBSH's point
  // in 198 of that track's 730 frames while RFSH's own point was free, too many for RBSH's 531 to
  // be a majority; the first round gave RFSH back its own points, the second gives RBSH its track).
  std::vector<uint8_t> touched(labels->num_frames(), 0);
  const std::vector<int32_t> passes_point_of_marker = labels->point_of_marker;
  for (int round = 0; round < options.max_rounds; ++round) {
    ++summary.rounds;
    if (!CheckRound(model, points, options, ik, track_of_point, num_tracks, round == 0,
                    passes_point_of_marker, labels, &touched, &summary))
      break;
  }
  summary.frames_changed = std::count(touched.begin(), touched.end(), 1);
  RecomputeReacquiredFlags(touched, labels);
  return summary;
}

}  // namespace mc
