#pragma once

// What the marker-IK benchmarks share (bench/solve_bench.cc,
// bench/simbody/simbody_bench.cc): a trial made the way mc-synth makes one,
// and a clock that a busy machine does not disturb. Header-only and C++17,
// because simbody_bench is compiled as C++17.

#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "formats/subject/model_file.h"
#include "tools/mc-synth/motion.h"

namespace mc::bench {

struct MarkerTrial {
  Model model;
  std::vector<MarkerPositions> targets;  // per frame, every marker present
  std::vector<Eigen::VectorXd> truth;    // per frame, the pose that made them
};

// models/<name>.yaml with its <markers>-marker set, mc-synth's procedural
// motion (the default mix of walking, turning, arm swings and squats) at
// 30 Hz, forward kinematics to the markers and Gaussian noise of noise_m per
// coordinate (seeded: every run sees the same data).
inline MarkerTrial MakeMarkerTrial(const std::string& name, int markers, double duration_s,
                                   double noise_m) {
  MarkerTrial trial;
  trial.model = ReadModelFile(std::string(MC_MODELS_DIR) + "/" + name + ".yaml");
  ReadMarkerSetFile(
      std::string(MC_MODELS_DIR) + "/" + name + ".markers" + std::to_string(markers) + ".yaml",
      &trial.model);
  ProceduralMotionOptions motion;
  motion.duration_s = duration_s;
  const Eigen::MatrixXd q = ProceduralMotion(trial.model, motion);
  KinematicsData data(trial.model);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, noise_m);
  for (int t = 0; t < q.rows(); ++t) {
    trial.truth.push_back(q.row(t).transpose());
    ForwardKinematics(trial.model, trial.truth.back(), &data);
    MarkerPositions targets(trial.model.num_markers(), 3);
    for (int m = 0; m < trial.model.num_markers(); ++m) {
      for (int k = 0; k < 3; ++k) targets(m, k) = data.marker_in_world[m][k] + noise(rng);
    }
    trial.targets.push_back(targets);
  }
  return trial;
}

// This thread's CPU time (ms): preemption by other processes does not count.
inline double ThreadCpuMs() {
  timespec now;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return now.tv_sec * 1e3 + now.tv_nsec * 1e-6;
}

}  // namespace mc::bench
