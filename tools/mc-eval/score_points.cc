#include "tools/mc-eval/score_points.h"

#include <string>
#include <vector>

#include "core/util/error.h"

namespace mc {

PointScore ScorePoints(const PointsData& points, const TruthData& truth, double gate_m) {
  MC_CHECK(gate_m > 0) << "gate_m " << gate_m;
  const int64_t frames = points.num_frames();
  RequireSameFrames(truth, frames);
  RequireTruthPart(!truth.marker_position.empty(), "/truth/marker_position",
                   "marker positions, which points are scored against");
  const int markers = truth.num_markers();
  const std::vector<uint8_t> reconstructable = ReconstructableMarkers(truth);

  PointScore score;
  score.frames = frames;
  score.points = points.num_points();
  ErrorStats errors;
  for (int64_t f = 0; f < frames; ++f) {
    const IndexRange range = points.Points(f);
    const double* true_position = &truth.marker_position[3 * static_cast<size_t>(f) * markers];
    const std::vector<MatchPair> pairs = GreedyMatch(
        static_cast<int>(range.size()), markers,
        [&](int a, int b) {
          const Eigen::Vector3d truth_b(true_position[3 * b], true_position[3 * b + 1],
                                        true_position[3 * b + 2]);
          return (points.position[range.begin + a] - truth_b).norm();  // NaN: no match
        },
        gate_m);
    std::vector<char> marker_found(markers, 0);
    for (const MatchPair& pair : pairs) {
      errors.Add(pair.distance);
      marker_found[pair.b] = 1;
    }
    score.matched += static_cast<int64_t>(pairs.size());
    for (int m = 0; m < markers; ++m) {
      if (!reconstructable[static_cast<size_t>(f) * markers + m]) continue;
      ++score.reconstructable;
      if (!marker_found[m]) ++score.missed;
    }
  }
  score.ghosts = score.points - score.matched;
  score.rms_mm = 1e3 * errors.Rms();
  score.max_mm = 1e3 * errors.Max();
  score.missed_rate =
      Ratio(static_cast<double>(score.missed), static_cast<double>(score.reconstructable));
  score.ghost_rate = Ratio(static_cast<double>(score.ghosts), static_cast<double>(score.points));
  return score;
}

}  // namespace mc
