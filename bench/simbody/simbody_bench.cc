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
// Equal convergence (bench/support/ik_optimum.h): per frame, the optimum is
// a very tight solve of the pure marker cost (ours, prior 1e-12, Newton
// steps, tolerances 1e-12) started from the solver's own result. A solver's
// distance to it is the RMS over markers of the distance between its marker
// positions and the optimum's (near the optimum, sqrt of the excess cost
// over the marker count); a configuration counts when the RMS of that over
// all frames is <= 10 um. The spread column is the same tight solve started
// from the true pose instead, against the first: where it is above 10 um
// (human115, human41 with 20 markers) the pure marker cost has several
// minima within reach and the 10 um test measures which minimum as much as
// convergence. Ours is also judged against the optimum of its own cost (the
// motion prior towards the previous frame's pose included, same tight
// solve), with that optimum's spread: "converged" when both are <= 10 um;
// a solver with a prior stays away from the pure optimum by the prior's
// bias however well it converges (human115/40 at prior 1e-6: ~15 um).
// Simbody's poses are read back into our coordinates (SimbodyModel::Pose).
// Ours runs at its default prior (1e-4) and at weaker ones, Simbody at
// accuracies 1e-5 (OpenSim's default), 1e-6 and 1e-7; the ratio uses the
// fastest configuration of each that counts.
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
#include "bench/support/ik_optimum.h"
#include "bench/support/marker_trial.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"

namespace mc {
namespace {

constexpr double kDurationS = 10.0;  // 300 frames
constexpr double kNoiseM = 0.001;
constexpr double kEqualConvergenceM = 10e-6;
constexpr double kFkToleranceM = 1e-9;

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
  double distance_rms_m = 0;  // to the pure marker cost's optimum (bench::IkOptimum)
  double spread_rms_m = 0;    // that optimum from the true pose vs from the solution
  double own_rms_m = 0;       // to the optimum of the solver's own cost (its prior)
  double own_spread_rms_m = 0;
  int failures = 0;
  bool Counts() const { return failures == 0 && distance_rms_m <= kEqualConvergenceM; }
  // Converged to the optimum of its own cost, and that optimum is unique to
  // within the same 10 um.
  bool Converged() const {
    return failures == 0 && own_rms_m <= kEqualConvergenceM &&
           own_spread_rms_m <= kEqualConvergenceM;
  }
};

// Frame times -> frames/s, median, p99; marker distances -> RMS.
Run Summarise(std::vector<double> frame_ms, const bench::RmsSum& pure, const bench::RmsSum& spread,
              const bench::RmsSum& own, const bench::RmsSum& own_spread) {
  Run run;
  double total = 0;
  for (double ms : frame_ms) total += ms;
  std::sort(frame_ms.begin(), frame_ms.end());
  run.frames_per_s = 1e3 * frame_ms.size() / total;
  run.median_ms = frame_ms[frame_ms.size() / 2];
  run.p99_ms = frame_ms[std::min(frame_ms.size() - 1, frame_ms.size() * 99 / 100)];
  run.distance_rms_m = pure.Rms();
  run.spread_rms_m = spread.Rms();
  run.own_rms_m = own.Rms();
  run.own_spread_rms_m = own_spread.Rms();
  return run;
}

Run RunOurs(const bench::MarkerTrial& trial, double prior_weight, int repeats) {
  const Model& model = trial.model;
  MarkerIkOptions options;  // mc-solve's defaults but for the prior
  options.prior_rotation_weight = options.prior_translation_weight = prior_weight;
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  std::vector<double> frame_ms;
  bench::RmsSum pure, spread, own, own_spread;
  bench::IkOptimum pure_optimum(model, bench::PureMarkerCost());
  bench::IkOptimum own_optimum(model, options);
  Eigen::VectorXd prior_pose;
  for (int r = 0; r < repeats; ++r) {
    Eigen::VectorXd q = trial.truth[0];
    for (size_t t = 0; t < trial.targets.size(); ++t) {
      if (r == 0) prior_pose = q;
      const double begin = bench::ThreadCpuMs();
      SolveMarkerIk(model, options, trial.targets[t], &q, &workspace, &summary);
      frame_ms.push_back(bench::ThreadCpuMs() - begin);
      if (r > 0) continue;
      pure_optimum.Measure(trial.targets[t], q, q, trial.truth[t], &pure, &spread);
      own_optimum.Measure(trial.targets[t], prior_pose, q, trial.truth[t], &own, &own_spread);
    }
  }
  Run run = Summarise(frame_ms, pure, spread, own, own_spread);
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
  bench::RmsSum pure, spread;
  int failures = 0;
  bench::IkOptimum pure_optimum(model, bench::PureMarkerCost());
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
    pure_optimum.Measure(trial.targets[t], q, q, trial.truth[t], &pure, &spread);
  }
  // Simbody's cost is the pure marker cost: its own optimum is that one.
  Run run = Summarise(frame_ms, pure, spread, pure, spread);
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
      "p99/med  to optimum um  spread um  counts  to own optimum um  own spread um  "
      "converged\n");
  for (int markers : {20, 40}) {
    std::vector<double> dofs, ours_ms, theirs_ms;
    for (const auto& [key, entry] : Results()) {
      if (key.first != markers) continue;
      const auto& [name, result] = entry;
      const Run* best_ours = nullptr;
      const Run* best_theirs = nullptr;
      const Run* converged_ours = nullptr;
      for (const Run& run : result.runs) {
        std::printf(
            "%-10s %7d %4d %-8s %7.0e %14.0f %10.4f %7.4f %8.2f %13.2f %10.2f  %-6s %17.2f "
            "%14.2f  %s%s\n",
            name.c_str(), markers, result.dof, run.solver.c_str(), run.setting, run.frames_per_s,
            run.median_ms, run.p99_ms, run.p99_ms / run.median_ms, run.distance_rms_m * 1e6,
            run.spread_rms_m * 1e6, run.Counts() ? "yes" : "no", run.own_rms_m * 1e6,
            run.own_spread_rms_m * 1e6, run.Converged() ? "yes" : "no",
            run.failures > 0 ? (" (" + std::to_string(run.failures) + " failed)").c_str() : "");
        const Run*& best = run.solver == "mc" ? best_ours : best_theirs;
        if (run.Counts() && (best == nullptr || run.frames_per_s > best->frames_per_s)) best = &run;
        if (run.solver == "mc" && run.Converged() &&
            (converged_ours == nullptr || run.frames_per_s > converged_ours->frames_per_s)) {
          converged_ours = &run;
        }
      }
      if (converged_ours != nullptr) {
        std::printf(
            "%-10s %7d %4d converged to its own cost's optimum (<= 10 um, unique to 10 um): mc "
            "(prior %.0e) %.0f frames/s, %.2f um, p99/median %.2f\n",
            name.c_str(), markers, result.dof, converged_ours->setting,
            converged_ours->frames_per_s, converged_ours->own_rms_m * 1e6,
            converged_ours->p99_ms / converged_ours->median_ms);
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
