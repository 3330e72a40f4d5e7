// Peer comparison: mc-solve's per-frame marker IK (SolveMarkerIk) against
// Simbody's Assembler with a Markers goal, the engine under OpenSim's inverse
// kinematics, on the same models, marker sets and marker data, both
// warm-started from the previous frame on one core (Simbody: track() per
// frame and updateFromInternalState(), as OpenSim's AssemblySolver does).
//
// Data as bench/solve_bench.cc: mc-synth's procedural motion at 30 Hz, forward
// kinematics to the markers, 1 mm Gaussian noise per coordinate, every marker
// present; models/human20, 34, 41, 115 with their 20- and 40-marker sets.
// Joint limits are removed for both solvers (Simbody's ball mobilizers are
// quaternions, the Assembler cannot bound them like our rotation-vector box).
//
// Equal convergence: per frame, the optimum is a very tight solve of the
// pure marker cost (ours, prior 1e-12, tolerances 1e-12) started from the
// solver's own result: started from the true pose instead, it ended 40 to
// 1300 um from both solvers' results on human41 with 20 markers and on
// human115, which then measured which minimum rather than convergence.
// A solver's distance to it is the RMS over markers of the distance between
// its marker positions and the optimum's (near the optimum, sqrt of the
// excess cost over the marker count); a configuration counts when the RMS of
// that over all frames is <= 10 um. Simbody's poses are read back into our
// coordinates (SimbodyModel::Pose). Ours runs at its default prior
// (1e-4) and at weaker ones, Simbody at accuracies 1e-5 (OpenSim's default),
// 1e-6 and 1e-7; the ratio uses the fastest configuration of each that counts.
// Frame times are thread CPU time. Debian's Simbody is a build without NDEBUG
// (asserts on), 1.3-2x slower than a Release build (DESIGN.md 7): the ratio is
// against that build.
//
// Before timing, each model's Simbody system is checked against our forward
// kinematics at random poses (markers within 1e-9 m); the bench stops if not.
//
//   build/bin/simbody_bench
//   build/bin/simbody_bench --benchmark_filter=human41/40

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "bench/simbody/model_to_simbody.h"
#include "bench/support/marker_trial.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"

namespace mc {
namespace {

constexpr double kDurationS = 10.0;  // 300 frames
constexpr double kNoiseM = 0.001;
constexpr double kEqualConvergenceM = 10e-6;
constexpr double kFkToleranceM = 1e-9;

// The optimum a solution converges to: a very tight solve of the pure marker
// cost (ours, prior 1e-12, tolerances 1e-12) started from it. Returns the RMS
// over markers of the distance between the solution's markers and the
// optimum's.
class Optimum {
 public:
  explicit Optimum(const Model& model) : model_(model), workspace_(model), fk_(model) {
    tight_.prior_rotation_weight = tight_.prior_translation_weight = 1e-12;
    tight_.default_rotation_weight = tight_.default_translation_weight = 1e-12;
    tight_.step_tolerance = 1e-12;
    tight_.cost_tolerance = 1e-15;
    tight_.max_iterations = 2000;
    // Newton steps: the same optimum (distances equal to 0.01 um on every
    // configuration of human115/40) in ~20 iterations instead of ~250.
    tight_.second_order = true;
  }
  double Distance(const MarkerPositions& targets, const Eigen::VectorXd& solution) {
    ForwardKinematics(model_, solution, &fk_);
    Eigen::VectorXd x = solution;
    SolveMarkerIk(model_, tight_, targets, &x, &workspace_, &summary_);
    double sum = 0;
    for (int m = 0; m < model_.num_markers(); ++m) {
      sum += (fk_.marker_in_world[m] - workspace_.kinematics().marker_in_world[m]).squaredNorm();
    }
    return std::sqrt(sum / model_.num_markers());
  }

 private:
  const Model& model_;
  MarkerIkOptions tight_;
  MarkerIkWorkspace workspace_;
  KinematicsData fk_;
  MarkerIkSummary summary_;
};

// The shared trial with joint limits removed (after the motion was made
// within them): Simbody's quaternion balls cannot be bounded like our box.
bench::MarkerTrial MakeTrial(const std::string& name, int markers) {
  bench::MarkerTrial trial = bench::MakeMarkerTrial(name, markers, kDurationS, kNoiseM);
  for (int i = 0; i < trial.model.num_dof(); ++i) {
    trial.model.mutable_dof(i).lower = -std::numeric_limits<double>::infinity();
    trial.model.mutable_dof(i).upper = std::numeric_limits<double>::infinity();
  }
  return trial;
}

// One solver configuration on one trial.
struct Run {
  std::string solver;  // "mc" or "simbody"
  double setting = 0;  // prior weight or accuracy
  double frames_per_s = 0, median_ms = 0, p99_ms = 0;
  double distance_rms_m = 0;  // to the optimum it converges to (Optimum)
  int failures = 0;
  bool Counts() const { return failures == 0 && distance_rms_m <= kEqualConvergenceM; }
};

// Frame times -> frames/s, median, p99; marker distances -> RMS.
Run Summarise(std::vector<double> frame_ms, double sum_squares, int64_t count) {  // of distances
  Run run;
  double total = 0;
  for (double ms : frame_ms) total += ms;
  std::sort(frame_ms.begin(), frame_ms.end());
  run.frames_per_s = 1e3 * frame_ms.size() / total;
  run.median_ms = frame_ms[frame_ms.size() / 2];
  run.p99_ms = frame_ms[std::min(frame_ms.size() - 1, frame_ms.size() * 99 / 100)];
  run.distance_rms_m = std::sqrt(sum_squares / std::max<int64_t>(1, count));
  return run;
}

Run RunOurs(const bench::MarkerTrial& trial, double prior_weight, int repeats) {
  const Model& model = trial.model;
  MarkerIkOptions options;  // mc-solve's defaults but for the prior
  options.prior_rotation_weight = options.prior_translation_weight = prior_weight;
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  std::vector<double> frame_ms;
  double sum_squares = 0;
  int64_t count = 0;
  Optimum optimum(model);
  for (int r = 0; r < repeats; ++r) {
    Eigen::VectorXd q = trial.truth[0];
    for (size_t t = 0; t < trial.targets.size(); ++t) {
      const double begin = bench::ThreadCpuMs();
      SolveMarkerIk(model, options, trial.targets[t], &q, &workspace, &summary);
      frame_ms.push_back(bench::ThreadCpuMs() - begin);
      if (r > 0) continue;
      const double d = optimum.Distance(trial.targets[t], q);
      sum_squares += d * d;
      ++count;
    }
  }
  Run run = Summarise(frame_ms, sum_squares, count);
  run.solver = "mc";
  run.setting = prior_weight;
  return run;
}

Run RunSimbody(const bench::MarkerTrial& trial, SimbodyModel* simbody, double accuracy) {
  const Model& model = trial.model;
  SimTK::State state = simbody->system().getDefaultState();
  simbody->SetPose(trial.truth[0], &state);
  SimTK::Assembler assembler(simbody->system());
  assembler.setAccuracy(accuracy);
  auto* markers = new SimTK::Markers();  // the assembler adopts it
  simbody->AddMarkers(markers);
  assembler.adoptAssemblyGoal(markers);
  SimTK::Array_<SimTK::Vec3> observations(model.num_markers());
  auto load = [&](size_t t) {
    for (int m = 0; m < model.num_markers(); ++m) {
      observations[m] =
          SimTK::Vec3(trial.targets[t](m, 0), trial.targets[t](m, 1), trial.targets[t](m, 2));
    }
  };
  // Initialised once at the first frame's true pose, as OpenSim does from
  // its initial state; every frame after it is track() from the last.
  markers->defineObservationOrder(SimTK::Array_<SimTK::Markers::MarkerIx>());
  load(0);
  markers->moveAllObservations(observations);
  assembler.initialize(state);
  std::vector<double> frame_ms;
  double sum_squares = 0;
  int64_t count = 0;
  int failures = 0;
  Optimum optimum(model);
  Eigen::VectorXd q = trial.truth[0];
  for (size_t t = 0; t < trial.targets.size(); ++t) {
    load(t);
    const double begin = bench::ThreadCpuMs();
    try {
      markers->moveAllObservations(observations);
      if (t == 0) {
        assembler.assemble();
      } else {
        assembler.track(static_cast<double>(t) / 30.0);
      }
      assembler.updateFromInternalState(state);
    } catch (const std::exception&) {
      ++failures;
    }
    frame_ms.push_back(bench::ThreadCpuMs() - begin);
    simbody->system().realize(state, SimTK::Stage::Position);
    q = simbody->Pose(state, q);
    const double d = optimum.Distance(trial.targets[t], q);
    sum_squares += d * d;
    ++count;
  }
  Run run = Summarise(frame_ms, sum_squares, count);
  run.solver = "simbody";
  run.setting = accuracy;
  run.failures = failures;
  return run;
}

struct Result {
  int dof = 0;
  double fk_difference_m = 0;
  std::vector<Run> runs;
};
std::map<std::pair<int, int>, std::pair<std::string, Result>>& Results() {
  static std::map<std::pair<int, int>, std::pair<std::string, Result>> results;
  return results;
}

void BM_Peer(benchmark::State& state, const std::string& name, int markers) {
  for (auto _ : state) {
    const bench::MarkerTrial trial = MakeTrial(name, markers);
    SimbodyModel simbody(trial.model);
    Result result;
    result.dof = trial.model.num_dof();
    // FK agreement at random poses: every coordinate uniform in +-1 (rad or m).
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    std::vector<Eigen::VectorXd> poses(20, Eigen::VectorXd(trial.model.num_dof()));
    for (Eigen::VectorXd& q : poses) {
      for (int i = 0; i < q.size(); ++i) q[i] = uniform(rng);
    }
    result.fk_difference_m = MaxMarkerDifference(trial.model, &simbody, poses);
    if (!(result.fk_difference_m <= kFkToleranceM)) {
      state.SkipWithError(("Simbody's forward kinematics differ from ours by " +
                           std::to_string(result.fk_difference_m) + " m")
                              .c_str());
      return;
    }
    for (double prior : {1e-4, 1e-6, 1e-8}) result.runs.push_back(RunOurs(trial, prior, 3));
    for (double accuracy : {1e-5, 1e-6, 1e-7})
      result.runs.push_back(RunSimbody(trial, &simbody, accuracy));
    state.counters["dof"] = result.dof;
    Results()[{markers, result.dof}] = {name, result};
  }
}

void RegisterAll() {
  for (int markers : {20, 40}) {
    for (const char* name : {"human20", "human34", "human41", "human115"}) {
      benchmark::RegisterBenchmark(
          (std::string("Peer/") + name + "/" + std::to_string(markers)).c_str(),
          [name = std::string(name), markers](benchmark::State& state) {
            BM_Peer(state, name, markers);
          })
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
}

// Least-squares slope of log(mean frame time) against log(DOF).
double Exponent(const std::vector<double>& dof, const std::vector<double>& ms) {
  double mx = 0, my = 0;
  const size_t n = dof.size();
  for (size_t i = 0; i < n; ++i) mx += std::log(dof[i]), my += std::log(ms[i]);
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < n; ++i) {
    sxy += (std::log(dof[i]) - mx) * (std::log(ms[i]) - my);
    sxx += (std::log(dof[i]) - mx) * (std::log(dof[i]) - mx);
  }
  return sxy / sxx;
}

void PrintTable() {
  std::printf(
      "\nmodel      markers DOF  solver   setting  frames/s/core  median ms  p99 ms  "
      "p99/med  dist. to optimum um  counts\n");
  for (int markers : {20, 40}) {
    std::vector<double> dofs, ours_ms, theirs_ms;
    for (const auto& [key, entry] : Results()) {
      if (key.first != markers) continue;
      const auto& [name, result] = entry;
      const Run* best_ours = nullptr;
      const Run* best_theirs = nullptr;
      for (const Run& run : result.runs) {
        std::printf(
            "%-10s %7d %4d %-8s %7.0e %14.0f %10.4f %7.4f %8.2f %20.2f  %s%s\n", name.c_str(),
            markers, result.dof, run.solver.c_str(), run.setting, run.frames_per_s, run.median_ms,
            run.p99_ms, run.p99_ms / run.median_ms, run.distance_rms_m * 1e6,
            run.Counts() ? "yes" : "no",
            run.failures > 0 ? (" (" + std::to_string(run.failures) + " failed)").c_str() : "");
        const Run*& best = run.solver == "mc" ? best_ours : best_theirs;
        if (run.Counts() && (best == nullptr || run.frames_per_s > best->frames_per_s)) best = &run;
      }
      std::printf("%-10s %7d %4d FK check: Simbody within %.1e m of ours\n", name.c_str(), markers,
                  result.dof, result.fk_difference_m);
      if (best_ours != nullptr && best_theirs != nullptr) {
        std::printf(
            "%-10s %7d %4d at equal convergence (<= 10 um): mc (prior %.0e) %.0f frames/s, "
            "Simbody (accuracy %.0e) %.0f frames/s: %.1fx\n",
            name.c_str(), markers, result.dof, best_ours->setting, best_ours->frames_per_s,
            best_theirs->setting, best_theirs->frames_per_s,
            best_ours->frames_per_s / best_theirs->frames_per_s);
        dofs.push_back(result.dof);
        ours_ms.push_back(1e3 / best_ours->frames_per_s);
        theirs_ms.push_back(1e3 / best_theirs->frames_per_s);
      } else {
        std::printf("%-10s %7d %4d no configuration of %s reached 10 um\n", name.c_str(), markers,
                    result.dof, best_ours == nullptr ? "mc" : "Simbody");
      }
    }
    if (dofs.size() >= 2) {
      std::printf("%d markers: frame time ~ DOF^%.2f (mc), DOF^%.2f (Simbody), over %zu models\n",
                  markers, Exponent(dofs, ours_ms), Exponent(dofs, theirs_ms), dofs.size());
    }
  }
}

}  // namespace
}  // namespace mc

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  mc::RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  mc::PrintTable();
  return 0;
}
