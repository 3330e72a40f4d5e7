#include "tools/mc-eval/eval_common.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace mc {

std::vector<MatchPair> GreedyMatch(int num_a, int num_b,
                                   const std::function<double(int a, int b)>& distance,
                                   double gate) {
  std::vector<MatchPair> candidates;
  for (int a = 0; a < num_a; ++a) {
    for (int b = 0; b < num_b; ++b) {
      const double d = distance(a, b);
      if (d <= gate) candidates.push_back({a, b, d});  // false for NaN
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const MatchPair& x, const MatchPair& y) {
    if (x.distance != y.distance) return x.distance < y.distance;
    if (x.a != y.a) return x.a < y.a;
    return x.b < y.b;
  });
  std::vector<char> a_taken(num_a, 0), b_taken(num_b, 0);
  std::vector<MatchPair> pairs;
  for (const MatchPair& pair : candidates) {
    if (a_taken[pair.a] || b_taken[pair.b]) continue;
    a_taken[pair.a] = 1;
    b_taken[pair.b] = 1;
    pairs.push_back(pair);
  }
  return pairs;
}

double ErrorStats::Rms() const {
  return count_ > 0 ? std::sqrt(sum_squares_ / static_cast<double>(count_)) : kEvalNaN;
}

double Ratio(double numerator, double denominator) {
  return denominator != 0 ? numerator / denominator : kEvalNaN;
}

std::vector<uint8_t> ReconstructableMarkers(const TruthData& truth, int min_cameras) {
  const int64_t frames = truth.num_frames;
  const int markers = truth.num_markers();
  std::vector<uint8_t> result(static_cast<size_t>(frames) * markers, 0);
  if (truth.projection_offsets.empty()) {
    if (truth.marker_position.empty()) return result;
    for (size_t slot = 0; slot < result.size(); ++slot) {
      const double* p = &truth.marker_position[3 * slot];
      result[slot] = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    }
    return result;
  }
  std::vector<int> cameras_seeing(markers);
  for (int64_t f = 0; f < frames; ++f) {
    std::fill(cameras_seeing.begin(), cameras_seeing.end(), 0);
    for (int c = 0; c < truth.num_cameras(); ++c) {
      const IndexRange range = truth.Projections(f, c);
      for (int64_t i = range.begin; i < range.end; ++i) {
        if (truth.projection_visible[i]) ++cameras_seeing[truth.projection_marker[i]];
      }
    }
    for (int m = 0; m < markers; ++m) {
      result[static_cast<size_t>(f) * markers + m] = cameras_seeing[m] >= min_cameras;
    }
  }
  return result;
}

void RequireSameFrames(const TruthData& truth, int64_t frames) {
  if (truth.num_frames == frames) return;
  throw InputError("", "/frame_index",
                   "the file has " + std::to_string(frames) + " frames but its truth " +
                       std::to_string(truth.num_frames),
                   "score a file against the truth of the same trial");
}

void RequireTruthPart(bool present, const std::string& place, const std::string& what,
                      const std::string& remedy) {
  if (!present) throw InputError("", place, "the truth has no " + what, remedy);
}

}  // namespace mc
