#pragma once

// A spatial hash of a frame's points in cubic cells, for "which points lie
// within r of x" in O(points near x) rather than O(points): the labeling's
// candidate search (assignment.h) and the swap check's pair search
// (swap_check.h) share it. Built once per query set without allocation
// after Reserve.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace mc {

class PointHash {
 public:
  // Beyond this many cells a query visits every point instead.
  static constexpr int kMaxQueryCells = 343;  // 7^3

  void Reserve(int max_points);

  // Hashes points[0, num_points) into cells of edge `cell` (> 0); a point
  // with skip[p] != 0 (skip may be nullptr) or a non-finite coordinate is
  // left out.
  void Build(const Eigen::Vector3d* points, int num_points, double cell,
             const uint8_t* skip = nullptr);

  // Calls visit(p, x, in) for the points of every cell the cube of half
  // edge `radius` around `centre` overlaps (or, for a cube of more than
  // kMaxQueryCells cells or more cells than points, for every point), in a
  // fixed order; `in` is false for a point of another cell sharing a
  // bucket, or one left out: the caller tests its own distance and keeps
  // only `in` points, which lets a dense neighbourhood be gathered without
  // a branch per point.
  template <typename Visit>
  void ForEachNear(const Eigen::Vector3d& centre, double radius, Visit&& visit) const;

 private:
  static constexpr int kBuckets = 1024;  // power of two
  static constexpr int kLeftOut = std::numeric_limits<int>::min();
  static int Bucket(int64_t x, int64_t y, int64_t z) {
    const uint64_t h = static_cast<uint64_t>(x) * 73856093ULL ^
                       static_cast<uint64_t>(y) * 19349663ULL ^
                       static_cast<uint64_t>(z) * 83492791ULL;
    return static_cast<int>(h & (kBuckets - 1));
  }

  const Eigen::Vector3d* points_ = nullptr;
  int num_points_ = 0;
  double cell_ = 1;
  std::vector<int> bucket_start_, bucket_count_;
  std::vector<int> point_cell_;  // 3 per point; kLeftOut when left out
  // Each bucket's points with their positions and cells, contiguous: a
  // query reads them in one pass.
  struct Entry {
    Eigen::Vector3d x;
    int cell[3];
    int point;
  };
  std::vector<Entry> entries_;
};

template <typename Visit>
void PointHash::ForEachNear(const Eigen::Vector3d& centre, double radius, Visit&& visit) const {
  int lo[3], hi[3];
  int64_t query_cells = 1;
  for (int k = 0; k < 3; ++k) {
    lo[k] = static_cast<int>(std::floor((centre[k] - radius) / cell_));
    hi[k] = static_cast<int>(std::floor((centre[k] + radius) / cell_));
    query_cells *= hi[k] - lo[k] + 1;
  }
  if (query_cells > kMaxQueryCells || query_cells > num_points_) {
    for (int p = 0; p < num_points_; ++p) visit(p, points_[p], point_cell_[3 * p] != kLeftOut);
    return;
  }
  for (int x = lo[0]; x <= hi[0]; ++x) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      for (int z = lo[2]; z <= hi[2]; ++z) {
        const int b = Bucket(x, y, z);
        for (int i = bucket_start_[b]; i < bucket_start_[b + 1]; ++i) {
          const Entry& e = entries_[i];
          visit(e.point, e.x, e.cell[0] == x && e.cell[1] == y && e.cell[2] == z);
        }
      }
    }
  }
}

}  // namespace mc
