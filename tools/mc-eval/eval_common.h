#pragma once

// Pieces every mc-eval metric shares: one-to-one greedy matching under a gate,
// error statistics, and which true markers a reconstruction could have found.

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "formats/stage/truth.h"

namespace mc {

inline constexpr double kEvalNaN = std::numeric_limits<double>::quiet_NaN();

// One pair of a matching: item `a` of the first set with item `b` of the
// second, `distance` apart.
struct MatchPair {
  int a = -1;
  int b = -1;
  double distance = 0;
};

// Matches items of two sets one to one, greedily by distance: of all pairs
// with distance <= gate, the closest pair is taken first, then the closest
// pair among the items still free, and so on. Ties go to the lower (a, b)
// index, so the result is deterministic. Pairs whose distance is NaN never
// match. Returns the pairs in the order taken (ascending distance).
std::vector<MatchPair> GreedyMatch(int num_a, int num_b,
                                   const std::function<double(int a, int b)>& distance,
                                   double gate);

// Accumulates error magnitudes: count, RMS and maximum.
class ErrorStats {
 public:
  void Add(double error) {
    ++count_;
    sum_squares_ += error * error;
    if (error > max_) max_ = error;
  }
  void Merge(const ErrorStats& other) {
    count_ += other.count_;
    sum_squares_ += other.sum_squares_;
    if (other.max_ > max_) max_ = other.max_;
  }
  int64_t count() const { return count_; }
  // NaN when nothing was added.
  double Rms() const;
  double Max() const { return count_ > 0 ? max_ : kEvalNaN; }

 private:
  int64_t count_ = 0;
  double sum_squares_ = 0;
  double max_ = 0;
};

// numerator / denominator, or NaN when the denominator is 0 (a rate of
// nothing is no rate).
double Ratio(double numerator, double denominator);

// Per frame and marker (T*M, row-major): 1 when a reconstruction could have
// found the marker: at least `min_cameras` cameras saw it (truth projections
// with the visible flag). A truth without projections (not a virtual-studio
// trial) falls back to "the true position is known" (finite).
std::vector<uint8_t> ReconstructableMarkers(const TruthData& truth, int min_cameras = 2);

// Throws an InputError unless the truth is of a trial with `frames` frames.
void RequireSameFrames(const TruthData& truth, int64_t frames);

// Throws an InputError naming `place` (e.g. "/truth/q") when the part of the
// truth a metric is scored against is absent: "the truth has no `what`".
void RequireTruthPart(bool present, const std::string& place, const std::string& what,
                      const std::string& remedy = "use a truth written by mc-synth");

}  // namespace mc
