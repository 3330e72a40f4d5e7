#pragma once

// Medians as the tools use them: the middle element after a partial sort,
// for an even count the upper of the two middle ones (not their mean). Every
// caller thresholds or scales with it, and the project's figures were
// measured with exactly this value; a mean of the two would change them.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include "core/util/error.h"

namespace mc {

// The median of `values` (reordered in place; std::nth_element). `values`
// must not be empty.
template <typename T>
T MedianInPlace(std::span<T> values) {
  MC_CHECK(!values.empty()) << "the median of nothing";
  const auto middle = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// The median of a copy of `values`; `if_empty` when there are none.
double Median(std::vector<double> values,
              double if_empty = std::numeric_limits<double>::quiet_NaN());

// The median of the last `N` values added (fewer until N have come), for
// "this frame's residual against the recent ones". Allocation-free.
template <int N>
class RunningMedian {
  static_assert(N > 0);

 public:
  void Add(double value) {
    recent_[next_] = value;
    next_ = (next_ + 1) % N;
    size_ = std::min(size_ + 1, N);
  }
  void Clear() { size_ = next_ = 0; }
  int size() const { return size_; }

  // NaN while empty.
  double Median() const {
    if (size_ == 0) return std::numeric_limits<double>::quiet_NaN();
    std::copy(recent_.begin(), recent_.begin() + size_, sorted_.begin());
    return MedianInPlace(std::span<double>(sorted_.data(), size_));
  }

 private:
  std::array<double, N> recent_{};
  mutable std::array<double, N> sorted_{};  // scratch for Median()
  int size_ = 0, next_ = 0;
};

}  // namespace mc
