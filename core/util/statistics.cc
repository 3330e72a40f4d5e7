#include "core/util/statistics.h"

namespace mc {

double Median(std::vector<double> values, double if_empty) {
  if (values.empty()) return if_empty;
  return MedianInPlace(std::span<double>(values));
}

}  // namespace mc
