#include "pipeline/labeling/point_hash.h"

#include <algorithm>

namespace mc {
namespace {

template <typename T>
void GrowTo(std::vector<T>* v, size_t n) {
  if (v->size() < n) v->resize(n);
}

}  // namespace

void PointHash::Reserve(int max_points) {
  const size_t n = std::max(1, max_points);
  GrowTo(&bucket_start_, kBuckets + 1);
  GrowTo(&bucket_count_, kBuckets);
  GrowTo(&point_cell_, 3 * n);
  GrowTo(&entries_, n);
}

void PointHash::Build(const Eigen::Vector3d* points, int num_points, double cell,
                      const uint8_t* skip) {
  points_ = points;
  num_points_ = num_points;
  cell_ = cell;
  GrowTo(&bucket_start_, kBuckets + 1);
  GrowTo(&bucket_count_, kBuckets);
  GrowTo(&point_cell_, 3 * static_cast<size_t>(num_points));
  GrowTo(&entries_, num_points);
  // Counting sort of the points into their buckets.
  std::fill(bucket_count_.begin(), bucket_count_.begin() + kBuckets, 0);
  int* cells = point_cell_.data();
  for (int p = 0; p < num_points; ++p) {
    const Eigen::Vector3d& x = points[p];
    if ((skip != nullptr && skip[p]) || !x.allFinite()) {
      cells[3 * p] = kLeftOut;
      continue;
    }
    for (int k = 0; k < 3; ++k) cells[3 * p + k] = static_cast<int>(std::floor(x[k] / cell));
    ++bucket_count_[Bucket(cells[3 * p], cells[3 * p + 1], cells[3 * p + 2])];
  }
  bucket_start_[0] = 0;
  for (int b = 0; b < kBuckets; ++b) bucket_start_[b + 1] = bucket_start_[b] + bucket_count_[b];
  std::fill(bucket_count_.begin(), bucket_count_.begin() + kBuckets, 0);
  for (int p = 0; p < num_points; ++p) {
    if (cells[3 * p] == kLeftOut) continue;
    const int b = Bucket(cells[3 * p], cells[3 * p + 1], cells[3 * p + 2]);
    entries_[bucket_start_[b] + bucket_count_[b]++] = {
        points[p], {cells[3 * p], cells[3 * p + 1], cells[3 * p + 2]}, p};
  }
}

}  // namespace mc
