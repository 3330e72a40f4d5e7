#include "pipeline/labeling/assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/error.h"

namespace mc {
namespace {

// Cells of twice the smallest gate: a marker's gate (up to ~3x the base
// gate after a gap or for a fast marker) spans 2-4 cells per axis instead
// of 3-8, and a wide gate no longer scans every point.
constexpr double kCellGates = 2.0;
constexpr double kNoEdge = 1e6;  // cost of a pair that is not a candidate
constexpr double kImprovement = 1e-12;

template <typename T>
void GrowTo(std::vector<T>* v, size_t n) {
  if (v->size() < n) v->resize(n);
}

}  // namespace

const char* ToString(AssignmentMethod method) {
  return method == AssignmentMethod::kExact ? "exact" : "local";
}

bool ParseAssignmentMethod(const std::string& text, AssignmentMethod* method) {
  if (text == "exact") {
    *method = AssignmentMethod::kExact;
  } else if (text == "local") {
    *method = AssignmentMethod::kLocalExchange;
  } else {
    return false;
  }
  return true;
}

void LabelAssigner::Reserve(int max_markers, int max_points) {
  const size_t m = std::max(1, max_markers), n = std::max(1, max_points);
  GrowTo(&cand_offsets_, m + 1);
  // The worst case (every marker's gate holds every point), so that wide
  // gates after a gap never allocate mid-trial.
  cand_point_.reserve(m * n);
  cand_cost_.reserve(m * n);
  hash_.Reserve(static_cast<int>(n));
  GrowTo(&gathered_point_, n + 1);
  GrowTo(&gathered_d2_, n + 1);
  GrowTo(&owner_of_point_, n);
  GrowTo(&current_cost_, m);
  pairs_.reserve(m * n);
  GrowTo(&row_marker_, m);
  GrowTo(&point_claims_, n);
  // The solver: at most m rows and n + m columns.
  for (auto* v : {&u_, &row_dist_}) GrowTo(v, m);
  for (auto* v : {&row_to_col_, &scanned_rows_}) GrowTo(v, m);
  v_.resize(std::max(v_.size(), n + m), 0.0);
  minv_.resize(std::max(minv_.size(), n + m), std::numeric_limits<double>::infinity());
  p_.resize(std::max(p_.size(), n + m), -1);
  used_.resize(std::max(used_.size(), n + m), 0);
  for (auto* v : {&way_, &touched_}) GrowTo(v, n + m);
}

void LabelAssigner::BuildCandidates(const AssignmentInput& in) {
  const int M = in.num_markers, N = in.num_points;
  GrowTo(&cand_offsets_, M + 1);
  cand_point_.clear();
  cand_cost_.clear();
  double cell = std::numeric_limits<double>::infinity();
  for (int m = 0; m < M; ++m) {
    if (in.gate_m[m] > 0 && (in.fixed == nullptr || !in.fixed[m]))
      cell = std::min(cell, in.gate_m[m]);
  }
  cell *= kCellGates;
  if (!std::isfinite(cell) || N == 0) {
    std::fill(cand_offsets_.begin(), cand_offsets_.begin() + M + 1, 0);
    return;
  }
  hash_.Build(in.points, N, cell, in.taken);
  // A marker gathers each point at most once, and writes one past the last.
  GrowTo(&gathered_point_, N + 1);
  GrowTo(&gathered_d2_, N + 1);

  int begin = 0;
  for (int m = 0; m < M; ++m) {
    cand_offsets_[m] = begin;
    const double gate = in.gate_m[m];
    if (!(gate > 0) || (in.fixed != nullptr && in.fixed[m]) || !in.predicted[m].allFinite()) {
      continue;
    }
    const Eigen::Vector3d& centre = in.predicted[m];
    const double gate2 = gate * gate;
    // The points within the gate, in scan order, gathered without a branch
    // per point (which of a dense neighbourhood's points fall inside is
    // unpredictable), then sorted by cost: the order the scan would give by
    // inserting each one (stable, ties in scan order).
    int found = 0;
    hash_.ForEachNear(centre, gate, [&](int p, const Eigen::Vector3d& x, bool in_cell) {
      const double d2 = (x - centre).squaredNorm();
      gathered_point_[found] = p;
      gathered_d2_[found] = d2;
      found += (d2 < gate2) & in_cell;
    });
    cand_point_.resize(begin + found);
    cand_cost_.resize(begin + found);
    for (int f = 0; f < found; ++f) {
      const double c = gathered_d2_[f] / gate2;
      int i = begin + f;
      for (; i > begin && cand_cost_[i - 1] > c; --i) {
        cand_cost_[i] = cand_cost_[i - 1];
        cand_point_[i] = cand_point_[i - 1];
      }
      cand_cost_[i] = c;
      cand_point_[i] = gathered_point_[f];
    }
    begin = static_cast<int>(cand_point_.size());
  }
  cand_offsets_[M] = begin;
}

void LabelAssigner::AssignLocalExchange(const AssignmentInput& in, int* point_of_marker) {
  const int M = in.num_markers, N = in.num_points;
  GrowTo(&owner_of_point_, N);
  GrowTo(&current_cost_, M);
  std::fill(owner_of_point_.begin(), owner_of_point_.begin() + N, -1);
  auto active = [&](int m) { return cand_offsets_[m + 1] > cand_offsets_[m]; };
  // Closest pairs first.
  pairs_.clear();
  for (int m = 0; m < M; ++m) {
    for (int i = cand_offsets_[m]; i < cand_offsets_[m + 1]; ++i) {
      pairs_.push_back({cand_cost_[i], m, cand_point_[i]});
    }
  }
  std::sort(pairs_.begin(), pairs_.end(),
            [](const Pair& a, const Pair& b) { return a.cost < b.cost; });
  for (int m = 0; m < M; ++m) {
    if (in.fixed != nullptr && in.fixed[m]) continue;
    point_of_marker[m] = -1;
    current_cost_[m] = 1.0;
  }
  for (const Pair& pair : pairs_) {
    if (point_of_marker[pair.marker] >= 0 || owner_of_point_[pair.point] >= 0) continue;
    point_of_marker[pair.marker] = pair.point;
    owner_of_point_[pair.point] = pair.marker;
    current_cost_[pair.marker] = pair.cost;
  }
  auto cost_of = [&](int m, int p) {
    for (int i = cand_offsets_[m]; i < cand_offsets_[m + 1]; ++i) {
      if (cand_point_[i] == p) return cand_cost_[i];
    }
    return 1.0 + kNoEdge;  // not a candidate
  };
  // Exchanges among neighbours (markers whose gates share a point): marker a
  // takes point p of b; b takes a's old point, its best free candidate, or
  // nothing, whichever is cheapest; kept when the pair's cost falls.
  for (int pass = 0; pass < 4; ++pass) {
    bool changed = false;
    for (int a = 0; a < M; ++a) {
      if (!active(a)) continue;
      for (int i = cand_offsets_[a]; i < cand_offsets_[a + 1]; ++i) {
        const int p = cand_point_[i];
        const double c_ap = cand_cost_[i];
        if (c_ap >= current_cost_[a] - kImprovement) break;  // sorted: none better follows
        const int b = owner_of_point_[p];
        const int pa = point_of_marker[a];
        if (b < 0) {
          if (pa >= 0) owner_of_point_[pa] = -1;
          point_of_marker[a] = p;
          owner_of_point_[p] = a;
          current_cost_[a] = c_ap;
          changed = true;
          break;
        }
        double best_b = 1.0;
        int best_point_b = -1;
        if (pa >= 0) {
          const double c = cost_of(b, pa);
          if (c < best_b) best_b = c, best_point_b = pa;
        }
        for (int j = cand_offsets_[b]; j < cand_offsets_[b + 1]; ++j) {
          const int q = cand_point_[j];
          if (cand_cost_[j] >= best_b) break;
          if (q != p && owner_of_point_[q] < 0) {
            best_b = cand_cost_[j];
            best_point_b = q;
            break;
          }
        }
        const double gain = current_cost_[a] + current_cost_[b] - c_ap - best_b;
        if (gain <= kImprovement) continue;
        if (pa >= 0) owner_of_point_[pa] = -1;
        point_of_marker[a] = p;
        owner_of_point_[p] = a;
        current_cost_[a] = c_ap;
        point_of_marker[b] = best_point_b;
        if (best_point_b >= 0) owner_of_point_[best_point_b] = b;
        current_cost_[b] = best_b;
        changed = true;
        break;
      }
    }
    if (!changed) break;
  }
}

void LabelAssigner::SolveShortestPaths(int rows, int cols) {
  // Successive shortest augmenting paths with row and column potentials (the
  // Hungarian method in Jonker-Volgenant's form), searched over the
  // candidate pairs only. Column j < cols is point j; column cols + r is row
  // r's own "no label" (cost 1, only row r reaches it). A row's search
  // mostly ends at its nearest candidate, so the work follows the candidate
  // pairs, not rows x columns.
  const int width = cols + rows;
  const double inf = std::numeric_limits<double>::infinity();
  GrowTo(&u_, rows);
  GrowTo(&row_dist_, rows);
  GrowTo(&scanned_rows_, rows);
  GrowTo(&row_to_col_, rows);
  // Between calls v_ is 0, minv_ infinite, p_ -1 and used_ 0 everywhere (a
  // search resets what it touched, a call the columns it matched), so a
  // call costs what its searches visit, not the width.
  if (v_.size() < static_cast<size_t>(width)) {
    v_.resize(width, 0.0);
    minv_.resize(width, inf);
    p_.resize(width, -1);
    used_.resize(width, 0);
    way_.resize(width);
    touched_.resize(width);
  }
  std::fill(u_.begin(), u_.begin() + rows, 0.0);
  for (int s = 0; s < rows; ++s) {
    row_to_col_[s] = -1;
    int touched = 0, scanned = 0;
    int r = s, end_col = -1;
    double r_dist = 0, end_dist = 0;
    for (;;) {
      // Relax row r's pairs; minv_ holds each reached column's distance.
      row_dist_[r] = r_dist;
      scanned_rows_[scanned++] = r;
      auto relax = [&](int j, double cost) {
        if (used_[j]) return;
        const double d = r_dist + cost - u_[r] - v_[j];
        if (d < minv_[j]) {
          if (minv_[j] == inf) touched_[touched++] = j;
          minv_[j] = d;
          way_[j] = r;
        }
      };
      const int k = row_marker_[r];
      for (int i = cand_offsets_[k]; i < cand_offsets_[k + 1]; ++i) {
        relax(cand_point_[i], cand_cost_[i]);
      }
      relax(cols + r, 1.0);
      // The nearest column not yet settled (row s's "no label" stays
      // reachable until it ends the search, so there is one).
      int j1 = -1;
      double nearest = inf;
      for (int t = 0; t < touched; ++t) {
        const int j = touched_[t];
        if (!used_[j] && minv_[j] < nearest) {
          nearest = minv_[j];
          j1 = j;
        }
      }
      used_[j1] = 1;
      if (p_[j1] < 0) {
        end_col = j1;
        end_dist = nearest;
        break;
      }
      r = p_[j1];
      r_dist = nearest;
    }
    // New potentials keep every reduced cost >= 0 and the path's at 0.
    for (int t = 0; t < scanned; ++t)
      u_[scanned_rows_[t]] += end_dist - row_dist_[scanned_rows_[t]];
    for (int t = 0; t < touched; ++t) {
      const int j = touched_[t];
      if (used_[j] && j != end_col) v_[j] -= end_dist - minv_[j];
    }
    // Augment along the path back to row s.
    for (int j = end_col;;) {
      const int row = way_[j];
      const int previous = row_to_col_[row];
      p_[j] = row;
      row_to_col_[row] = j;
      if (row == s) break;
      j = previous;
    }
    for (int t = 0; t < touched; ++t) {
      minv_[touched_[t]] = inf;
      used_[touched_[t]] = 0;
    }
  }
  // A matched column stays matched, so these are all the columns whose
  // potential moved.
  for (int r = 0; r < rows; ++r) {
    v_[row_to_col_[r]] = 0.0;
    p_[row_to_col_[r]] = -1;
  }
}

void LabelAssigner::AssignExact(const AssignmentInput& in, int* point_of_marker) {
  // A marker whose nearest candidate is in no other marker's gate takes it
  // (some optimum does so, and no other marker's choice depends on it).
  // The rest go into one search: a marker's search only reaches the
  // markers and points its gate connects it to, so independent groups cost
  // no more than solved apart.
  const int M = in.num_markers, N = in.num_points;
  GrowTo(&row_marker_, M);
  GrowTo(&point_claims_, N);
  std::fill(point_claims_.begin(), point_claims_.begin() + N, 0);
  for (int i = 0; i < cand_offsets_[M]; ++i) ++point_claims_[cand_point_[i]];
  int rows = 0;
  for (int m = 0; m < M; ++m) {
    if (in.fixed != nullptr && in.fixed[m]) continue;
    point_of_marker[m] = -1;
    if (cand_offsets_[m + 1] == cand_offsets_[m]) continue;
    const int nearest = cand_point_[cand_offsets_[m]];
    if (point_claims_[nearest] == 1) {
      point_of_marker[m] = nearest;
    } else {
      row_marker_[rows++] = m;
    }
  }
  SolveShortestPaths(rows, N);
  for (int r = 0; r < rows; ++r) {
    const int c = row_to_col_[r];
    point_of_marker[row_marker_[r]] = c < N ? c : -1;
  }
}

AssignmentResult LabelAssigner::Assign(AssignmentMethod method, const AssignmentInput& in,
                                       int* point_of_marker, uint8_t* exchanged) {
  GrowTo(&current_cost_, in.num_markers);
  BuildCandidates(in);
  if (method == AssignmentMethod::kExact) {
    AssignExact(in, point_of_marker);
  } else {
    AssignLocalExchange(in, point_of_marker);
  }
  AssignmentResult result;
  for (int m = 0; m < in.num_markers; ++m) {
    if (in.fixed != nullptr && in.fixed[m]) continue;
    const int begin = cand_offsets_[m], end = cand_offsets_[m + 1];
    if (exchanged != nullptr) exchanged[m] = 0;
    if (begin == end && !(in.gate_m[m] > 0)) continue;
    const int p = point_of_marker[m];
    if (p < 0) {
      result.cost += 1.0;
      continue;
    }
    ++result.num_labeled;
    for (int i = begin; i < end; ++i) {
      if (cand_point_[i] == p) {
        result.cost += cand_cost_[i];
        break;
      }
    }
    if (cand_point_[begin] != p) {
      ++result.num_exchanged;
      if (exchanged != nullptr) exchanged[m] = 1;
    }
  }
  return result;
}

}  // namespace mc
