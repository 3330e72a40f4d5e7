// mc-label's tracking loop per frame (predict -> label -> solve, with the
// refine, outlier and re-acquisition stages; pipeline/labeling/tracker.h), on
// one core, models/human41 with 20, 40, 80 and 160 markers, the exact
// assignment against the paper's local label exchanges in the same run.
//
// Frames are made here the way mc-synth's points look: the procedural mix
// motion at 30 Hz, forward kinematics to the markers, 0.24 mm Gaussian noise
// per point (the studio's triangulation RMS), 3 % ghost points uniform in
// the volume, points shuffled; no occlusion. 80 and 160 markers add copies of
// the 40-marker set 4 cm away on the same links. The tracker starts at the
// first frame's true pose; each benchmark iteration tracks the whole trial.
// Counters: frames/s (per core), labeled = fraction of marker-frames labeled
// with their own point, wrong = labeled with another point.
//
//   build/bin/label_bench
//   build/bin/label_bench --benchmark_filter=exact/40

#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "formats/subject/model_file.h"
#include "pipeline/labeling/tracker.h"
#include "tools/mc-synth/motion.h"

namespace mc {
namespace {

constexpr double kDurationS = 10.0;  // 300 frames
constexpr double kNoiseM = 0.00024;
constexpr double kGhostRate = 0.03;

struct Trial {
  Model model;
  std::vector<std::vector<Eigen::Vector3d>> points;  // per frame, shuffled
  std::vector<std::vector<int>> point_marker;        // per frame: the marker, -1 ghost
  Eigen::VectorXd start;
  int max_points = 0;
};

Trial MakeTrial(int markers) {
  Trial trial;
  trial.model = ReadModelFile(std::string(MC_MODELS_DIR) + "/human41.yaml");
  ReadMarkerSetFile(std::string(MC_MODELS_DIR) + "/human41.markers" +
                        std::to_string(markers <= 20 ? 20 : 40) + ".yaml",
                    &trial.model);
  std::mt19937_64 rng(11);
  if (markers > 40) {
    const std::vector<Marker> base = trial.model.markers();
    std::normal_distribution<double> direction(0, 1);
    for (int copy = 1; copy < markers / 40; ++copy) {
      for (const Marker& m : base) {
        Marker extra = m;
        extra.name = m.name + "_" + std::to_string(copy);
        const Eigen::Vector3d d(direction(rng), direction(rng), direction(rng));
        extra.marker_in_link += 0.04 * d.normalized();
        trial.model.AddMarker(extra);
      }
    }
  }
  ProceduralMotionOptions motion;
  motion.duration_s = kDurationS;
  const Eigen::MatrixXd q = ProceduralMotion(trial.model, motion);
  trial.start = q.row(0).transpose();
  KinematicsData data(trial.model);
  std::normal_distribution<double> noise(0.0, kNoiseM);
  std::poisson_distribution<int> ghosts(kGhostRate * trial.model.num_markers());
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int t = 0; t < q.rows(); ++t) {
    ForwardKinematics(trial.model, q.row(t).transpose(), &data);
    std::vector<std::pair<Eigen::Vector3d, int>> frame;
    for (int m = 0; m < trial.model.num_markers(); ++m) {
      frame.push_back(
          {data.marker_in_world[m] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), m});
    }
    for (int g = ghosts(rng); g > 0; --g) {
      frame.push_back(
          {Eigen::Vector3d(3 * uniform(rng) - 1.5, 3 * uniform(rng) - 1.5, 2 * uniform(rng)), -1});
    }
    std::shuffle(frame.begin(), frame.end(), rng);
    trial.points.emplace_back();
    trial.point_marker.emplace_back();
    for (const auto& [x, m] : frame) {
      trial.points.back().push_back(x);
      trial.point_marker.back().push_back(m);
    }
    trial.max_points = std::max<int>(trial.max_points, static_cast<int>(frame.size()));
  }
  return trial;
}

const Trial& CachedTrial(int markers) {
  static std::map<int, Trial> trials;
  auto it = trials.find(markers);
  if (it == trials.end()) it = trials.emplace(markers, MakeTrial(markers)).first;
  return it->second;
}

void BM_Track(benchmark::State& state, AssignmentMethod method) {
  const int markers = static_cast<int>(state.range(0));
  const Trial& trial = CachedTrial(markers);
  const int M = trial.model.num_markers();
  TrackerOptions options;
  options.assignment = method;
  Tracker tracker(trial.model, options, trial.max_points);
  std::vector<int32_t> point_of_marker(M);
  std::vector<uint8_t> flags(M);
  std::vector<float> confidence(M);
  std::vector<double> q(trial.model.num_dof());
  const FrameLabelsView view{point_of_marker.data(), flags.data(), confidence.data(), q.data()};
  int64_t frames = 0, correct = 0, wrong = 0, marker_frames = 0;
  for (auto _ : state) {
    tracker.Start(trial.start);
    for (size_t t = 0; t < trial.points.size(); ++t) {
      tracker.Step(trial.points[t].data(), static_cast<int>(trial.points[t].size()), view);
      for (int m = 0; m < M; ++m) {
        const int p = point_of_marker[m];
        if (p >= 0) (trial.point_marker[t][p] == m ? correct : wrong) += 1;
      }
      marker_frames += M;
    }
    frames += static_cast<int64_t>(trial.points.size());
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["labeled"] = static_cast<double>(correct) / std::max<int64_t>(1, marker_frames);
  state.counters["wrong"] = static_cast<double>(wrong);
  state.counters["markers"] = M;
}

BENCHMARK_CAPTURE(BM_Track, exact, AssignmentMethod::kExact)
    ->Arg(20)
    ->Arg(40)
    ->Arg(80)
    ->Arg(160)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Track, local, AssignmentMethod::kLocalExchange)
    ->Arg(20)
    ->Arg(40)
    ->Arg(80)
    ->Arg(160)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mc

BENCHMARK_MAIN();
