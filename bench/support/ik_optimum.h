#pragma once

// What the marker-IK benchmarks judge convergence by (bench/solve_bench.cc,
// bench/simbody/simbody_bench.cc): the optimum a per-frame solution should
// have reached, found by a very tight solve (Newton steps, tolerances 1e-12,
// up to 2000 iterations) started from that solution. Header-only and C++17
// (simbody_bench is compiled as C++17).
//
// Two costs, two optima:
// - the solver's own cost (its motion prior towards the previous frame's
//   pose, its weak pull of unobserved DOF): the distance to that optimum is
//   how far the solver stopped short, whatever the prior;
// - the pure marker cost (prior 1e-12): what a solver without a prior
//   (Simbody's Assembler) converges to; a solver with a prior stays away from
//   it by the prior's bias even when fully converged.
// Distances are the RMS over markers of the distance between the solution's
// markers and the optimum's: DOF that no marker sees (where the prior alone
// decides) do not count, and along a redundant chain any pose with the same
// markers is as good.
//
// Uniqueness: the same tight solve is also started from a second pose (the
// pose that made the data). When the two optima differ (the spread), the
// cost has more than one local minimum within reach and "the optimum" is
// only defined to within the spread: a distance below it measures which
// minimum a solver found as much as how far it converged. With 40 markers
// on human115 the pure marker cost has such minima (a 1 mm noise fit along
// chains that markers barely constrain); the default prior (1e-4) makes the
// optimum unique (with joint limits, on all but 1 of solve_bench's 600
// frames).

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"

namespace mc::bench {

// The tight solve of the cost that `cost`'s weights define (its prior and
// default-pose weights; per-DOF prior weights are not used by the benches).
inline MarkerIkOptions TightOptions(const MarkerIkOptions& cost) {
  MarkerIkOptions tight;
  tight.prior_rotation_weight = cost.prior_rotation_weight;
  tight.prior_translation_weight = cost.prior_translation_weight;
  tight.default_rotation_weight = cost.default_rotation_weight;
  tight.default_translation_weight = cost.default_translation_weight;
  tight.min_markers = cost.min_markers;
  tight.step_tolerance = 1e-12;
  tight.cost_tolerance = 1e-15;
  tight.max_iterations = 2000;
  // Newton steps: the same optimum as Gauss-Newton (distances equal to
  // 0.01 um on every configuration of human115/40) in ~20 iterations
  // instead of ~250.
  tight.second_order = true;
  return tight;
}

// The pure marker cost: every prior 1e-12.
inline MarkerIkOptions PureMarkerCost() {
  MarkerIkOptions cost;
  cost.prior_rotation_weight = cost.prior_translation_weight = 1e-12;
  cost.default_rotation_weight = cost.default_translation_weight = 1e-12;
  return cost;
}

// RMS of distances accumulated frame by frame.
struct RmsSum {
  double sum_squares = 0;
  int64_t count = 0;
  double max = 0;
  void Add(double distance) {
    sum_squares += distance * distance;
    ++count;
    max = std::max(max, distance);
  }
  double Rms() const { return std::sqrt(sum_squares / std::max<int64_t>(1, count)); }
};

class IkOptimum {
 public:
  IkOptimum(const Model& model, const MarkerIkOptions& cost)
      : model_(model),
        tight_(TightOptions(cost)),
        workspace_(model),
        solution_(model),
        optimum_(model) {}

  // The distance from `solution` (solved towards `targets` with the prior at
  // `prior_pose`) to the optimum reached from it, added to *distance; when
  // spread is given, also the distance between that optimum and the one
  // reached from `second_start`.
  void Measure(const MarkerPositions& targets, const Eigen::VectorXd& prior_pose,
               const Eigen::VectorXd& solution, const Eigen::VectorXd& second_start,
               RmsSum* distance, RmsSum* spread) {
    ForwardKinematics(model_, solution, &solution_);
    x_ = solution;
    SolveMarkerIk(model_, tight_, targets, prior_pose, &x_, &workspace_, &summary_);
    optimum_ = workspace_.kinematics();
    distance->Add(MarkerRms(solution_, optimum_));
    if (spread == nullptr) return;
    x_ = second_start;
    SolveMarkerIk(model_, tight_, targets, prior_pose, &x_, &workspace_, &summary_);
    spread->Add(MarkerRms(optimum_, workspace_.kinematics()));
  }

 private:
  double MarkerRms(const KinematicsData& a, const KinematicsData& b) const {
    double sum = 0;
    for (int m = 0; m < model_.num_markers(); ++m) {
      sum += (a.marker_in_world[m] - b.marker_in_world[m]).squaredNorm();
    }
    return std::sqrt(sum / model_.num_markers());
  }

  const Model& model_;
  MarkerIkOptions tight_;
  MarkerIkWorkspace workspace_;
  KinematicsData solution_, optimum_;
  Eigen::VectorXd x_;
  MarkerIkSummary summary_;
};

}  // namespace mc::bench
