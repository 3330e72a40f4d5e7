#pragma once

// Labeling as an assignment (the seed paper's step 2): measured points to the
// model's markers, minimising the sum of squared distances between predicted
// and measured positions. A gate around each predicted marker keeps far
// points from ever taking its label and splits the problem into small local
// ones.
//
// Costs are normalised by each marker's gate: a marker m labeled with point p
// costs |p - predicted_m|^2 / gate_m^2 (< 1 inside the gate); an unlabeled
// marker costs 1. Two solvers share the candidates:
//   kLocalExchange  the paper's: every marker takes its nearest free
//                   candidate (closest pairs first), then labels are exchanged
//                   between neighbouring markers (markers whose gates share a
//                   point) while an exchange lowers the total cost;
//   kExact          the optimum of that cost, by a shortest-augmenting-path
//                   (Jonker-Volgenant / Hungarian) solver over the candidate
//                   pairs only, with one "no label" column per marker (each
//                   marker's search stays within its group of markers whose
//                   gates share points: the paper's local problems).
// Candidates come from a spatial hash of the points (point_hash.h; cells of
// twice the smallest gate), so building them costs O(markers + points) for
// gates near the base gate and a fixed marker density.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/labeling/point_hash.h"

namespace mc {

enum class AssignmentMethod { kLocalExchange, kExact };
const char* ToString(AssignmentMethod method);  // "local", "exact"
bool ParseAssignmentMethod(const std::string& text, AssignmentMethod* method);

// What one assignment sees. Pointers stay owned by the caller.
struct AssignmentInput {
  const Eigen::Vector3d* predicted = nullptr;  // M predicted marker positions
  const double* gate_m = nullptr;              // M gates (> 0); a marker with gate 0 is skipped
  int num_markers = 0;
  const Eigen::Vector3d* points = nullptr;  // N measured points
  int num_points = 0;
  // N flags or nullptr: points with taken[p] != 0 are not candidates.
  const uint8_t* taken = nullptr;
  // M flags or nullptr: markers with fixed[m] != 0 are left out (already labeled).
  const uint8_t* fixed = nullptr;
};

struct AssignmentResult {
  double cost = 0;        // the normalised cost of the markers assigned here (see above)
  int num_labeled = 0;    // markers given a point
  int num_exchanged = 0;  // markers whose point is not their nearest candidate
};

// The candidates and solver buffers, sized once for the largest frame: no
// allocation per frame (Reserve grows them when a frame is larger).
class LabelAssigner {
 public:
  LabelAssigner() = default;
  void Reserve(int max_markers, int max_points);

  // Fills point_of_marker[m] (-1: no label; markers that are fixed or skipped
  // are not written) and exchanged[m] (nullptr allowed).
  AssignmentResult Assign(AssignmentMethod method, const AssignmentInput& input,
                          int* point_of_marker, uint8_t* exchanged = nullptr);

 private:
  void BuildCandidates(const AssignmentInput& input);
  void AssignLocalExchange(const AssignmentInput& input, int* point_of_marker);
  void AssignExact(const AssignmentInput& input, int* point_of_marker);
  // The min-cost assignment of `rows` markers (row_marker_) to their
  // candidate points (`cols` in all) or their own "no label"; row_to_col_
  // out (>= cols: no label).
  void SolveShortestPaths(int rows, int cols);

  // Candidates, CSR per marker, sorted by cost.
  std::vector<int> cand_offsets_, cand_point_;
  std::vector<double> cand_cost_;
  PointHash hash_;  // the usable points
  // One marker's points within its gate, before they are sorted.
  std::vector<int> gathered_point_;
  std::vector<double> gathered_d2_;
  // Local exchange.
  std::vector<int> owner_of_point_;
  std::vector<double> current_cost_;
  struct Pair {
    double cost;
    int marker, point;
  };
  std::vector<Pair> pairs_;
  // Exact: how many markers have each point as a candidate, the markers
  // left to the search, and the shortest-augmenting-path solver's state.
  std::vector<int> point_claims_, row_marker_;
  std::vector<double> u_, v_, minv_, row_dist_;
  std::vector<int> p_, way_, row_to_col_, touched_, scanned_rows_;
  std::vector<char> used_;
};

}  // namespace mc
