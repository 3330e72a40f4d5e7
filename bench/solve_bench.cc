// mc-solve's per-frame work: marker IK warm-started from the previous frame
// (SolveMarkerIk with mc-solve's default options), on one core, for
// models/human20, 34, 41 and 115 with their 20- and 40-marker sets.
//
// Frames are made here the way mc-synth makes them: the procedural motion
// (tools/mc-synth/motion.h, the default mix of walking, turning, arm swings
// and squats) at 30 Hz, forward kinematics to the markers, 1 mm Gaussian
// noise per coordinate, every marker present. Each benchmark iteration solves
// the whole trial in order; frames/s is per core (one thread). Frame times
// are thread CPU time (clock_gettime), so the figures hold on a loaded
// machine; a frame's time includes the clock's own cost (~0.1 us). After the
// Google Benchmark lines a table gives frames/s, median and p99 frame time,
// and the exponent b of time ~ DOF^b fitted over the models (per marker set),
// and how well each frame converged: on the first pass, the RMS over frames
// of the marker distance to the optimum of the same cost (motion prior
// included) that a very tight solve reaches from the frame's solution, and
// that optimum's spread (the same solve from the true pose:
// bench/support/ik_optimum.h). Those solves are not timed.
//
//   build/bin/solve_bench
//   build/bin/solve_bench --benchmark_filter=human115/40
//   build/bin/solve_bench --benchmark_filter=ParseModel  (the model YAML load)

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bench/support/ik_optimum.h"
#include "bench/support/marker_trial.h"
#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "formats/subject/model_file.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr double kDurationS = 20.0;  // 600 frames
constexpr double kNoiseM = 0.001;

struct Result {
  int dof = 0;
  double frames_per_s = 0;
  double median_ms = 0;
  double p99_ms = 0;
  double iterations = 0;
  double to_optimum_m = 0, max_to_optimum_m = 0, spread_m = 0;
};
std::map<std::pair<int, std::string>, Result>& Results() {
  static std::map<std::pair<int, std::string>, Result> results;
  return results;
}

void BM_SolveTrial(benchmark::State& state, const std::string& name, int markers) {
  const bench::MarkerTrial trial = bench::MakeMarkerTrial(name, markers, kDurationS, kNoiseM);
  const Model& model = trial.model;
  MarkerIkWorkspace workspace(model);
  MarkerIkOptions options;  // mc-solve's defaults
  MarkerIkSummary summary;
  Eigen::VectorXd q(model.num_dof());
  const int T = static_cast<int>(trial.targets.size());
  std::vector<double> frame_ms;
  frame_ms.reserve(static_cast<size_t>(T) * 64);
  int64_t iterations = 0, frames = 0;
  bench::IkOptimum optimum(model, options);
  bench::RmsSum to_optimum, spread;
  Eigen::VectorXd prior_pose(model.num_dof());
  for (auto _ : state) {
    q = trial.truth[0];
    const bool measure = frames == 0;
    for (int t = 0; t < T; ++t) {
      if (measure) prior_pose = q;
      const double begin = bench::ThreadCpuMs();
      SolveMarkerIk(model, options, trial.targets[t], &q, &workspace, &summary);
      frame_ms.push_back(bench::ThreadCpuMs() - begin);
      iterations += summary.iterations;
      if (measure) {
        state.PauseTiming();
        optimum.Measure(trial.targets[t], prior_pose, q, trial.truth[t], &to_optimum, &spread);
        state.ResumeTiming();
      }
    }
    frames += T;
    benchmark::DoNotOptimize(q.data());
  }
  std::sort(frame_ms.begin(), frame_ms.end());
  Result result;
  result.dof = model.num_dof();
  result.median_ms = frame_ms[frame_ms.size() / 2];
  result.p99_ms = frame_ms[std::min(frame_ms.size() - 1, frame_ms.size() * 99 / 100)];
  result.iterations = static_cast<double>(iterations) / std::max<int64_t>(1, frames);
  result.to_optimum_m = to_optimum.Rms();
  result.max_to_optimum_m = to_optimum.max;
  result.spread_m = spread.Rms();
  state.SetItemsProcessed(frames);
  state.counters["dof"] = model.num_dof();
  state.counters["median_ms"] = result.median_ms;
  state.counters["p99_ms"] = result.p99_ms;
  state.counters["iterations"] = result.iterations;
  double total_ms = 0;
  for (double ms : frame_ms) total_ms += ms;
  result.frames_per_s = 1e3 * frame_ms.size() / total_ms;
  Results()[{markers, name}] = result;
}

// The fixed cost each of mc-label, mc-solve and mc-export pays for its
// model: parsing the subject model's YAML (text read once, not timed).
void BM_ParseModel(benchmark::State& state, const std::string& name) {
  const std::string path = std::string(MC_MODELS_DIR) + "/" + name + ".yaml";
  const std::string text = yaml::ReadTextFile(path);
  for (auto _ : state) benchmark::DoNotOptimize(ParseModelYaml(text, path));
}

void RegisterAll() {
  for (const char* name : {"human41", "human115"}) {
    benchmark::RegisterBenchmark(
        (std::string("ParseModel/") + name).c_str(),
        [name = std::string(name)](benchmark::State& state) { BM_ParseModel(state, name); })
        ->Unit(benchmark::kMicrosecond);
  }
  for (int markers : {20, 40}) {
    for (const char* name : {"human20", "human34", "human41", "human115"}) {
      benchmark::RegisterBenchmark(
          (std::string("Solve/") + name + "/" + std::to_string(markers)).c_str(),
          [name = std::string(name), markers](benchmark::State& state) {
            BM_SolveTrial(state, name, markers);
          })
          ->Unit(benchmark::kMillisecond)
          ->MinTime(1.0);
    }
  }
}

void PrintTable() {
  std::printf(
      "\nmodel      markers  DOF   frames/s/core  median ms  p99 ms  p99/median  iter/frame  "
      "to optimum um (max)  spread um\n");
  for (int markers : {20, 40}) {
    std::vector<double> log_dof, log_ms;
    for (const auto& [key, r] : Results()) {
      if (key.first != markers) continue;
      std::printf("%-10s %7d %4d %14.0f %10.4f %7.4f %11.2f %11.2f %11.3f (%6.2f) %10.3f\n",
                  key.second.c_str(), markers, r.dof, r.frames_per_s, r.median_ms, r.p99_ms,
                  r.p99_ms / r.median_ms, r.iterations, r.to_optimum_m * 1e6,
                  r.max_to_optimum_m * 1e6, r.spread_m * 1e6);
      log_dof.push_back(std::log(r.dof));
      log_ms.push_back(std::log(1e3 / r.frames_per_s));
    }
    if (log_dof.size() >= 2) {
      // Least-squares slope of log(mean frame time) against log(DOF).
      double mx = 0, my = 0;
      for (size_t i = 0; i < log_dof.size(); ++i) mx += log_dof[i], my += log_ms[i];
      mx /= log_dof.size();
      my /= log_dof.size();
      double sxy = 0, sxx = 0;
      for (size_t i = 0; i < log_dof.size(); ++i) {
        sxy += (log_dof[i] - mx) * (log_ms[i] - my);
        sxx += (log_dof[i] - mx) * (log_dof[i] - mx);
      }
      std::printf("%d markers: frame time ~ DOF^%.2f (fitted over %zu models)\n", markers,
                  sxy / sxx, log_dof.size());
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
