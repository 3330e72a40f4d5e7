// mc-label's tracking loop per frame (predict -> label -> solve, with the
// refine, outlier and re-acquisition stages; pipeline/labeling/tracker.h), on
// one core:
//   BM_Track        models/human41 with 20, 40, 80, 160 and 320 markers, the
//                   exact assignment against the paper's local label
//                   exchanges in the same run;
//   BM_TrackDof     40 markers on human20, human34, human41, human115 (20 to
//                   115 DOF);
//   BM_TwoSubjects  two human41/40 subjects in one volume (80 markers), one
//                   tracker each on the frame's points.
//
// Frames are made here the way mc-synth's points look: the procedural mix
// motion at 30 Hz, forward kinematics to the markers, 0.24 mm Gaussian noise
// per point (the studio's triangulation RMS), 3 % ghost points uniform in
// the volume, points shuffled; no occlusion. 80 and 160 markers add copies of
// the 40-marker set 4 cm away on the same links (clusters of 2 and 4); 320
// adds a second such family of clusters, each cluster centre 12 cm from its
// base marker (80 clusters of 4). The tracker starts at the first frame's
// true pose; each benchmark iteration tracks the whole trial.
// Counters: frames/s (per core), labeled = fraction of marker-frames labeled
// with their own point, wrong = labeled with another point, and the
// microseconds per frame of each phase of Tracker::Step (TrackerTimings).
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

// Copies of `base` on the same links, each `distance` away in a random
// direction, named with `suffix` and a number.
void AddCopies(const std::vector<Marker>& base, int copies, double distance,
               const std::string& suffix, std::mt19937_64* rng, Model* model) {
  std::normal_distribution<double> direction(0, 1);
  for (int copy = 1; copy <= copies; ++copy) {
    for (const Marker& m : base) {
      Marker extra = m;
      extra.name = m.name + suffix + std::to_string(copy);
      const Eigen::Vector3d d(direction(*rng), direction(*rng), direction(*rng));
      extra.marker_in_link += distance * d.normalized();
      model->AddMarker(extra);
    }
  }
}

Model BenchModel(const std::string& name, int markers, std::mt19937_64* rng) {
  Model model = ReadModelFile(std::string(MC_MODELS_DIR) + "/" + name + ".yaml");
  ReadMarkerSetFile(std::string(MC_MODELS_DIR) + "/" + name + ".markers" +
                        std::to_string(markers <= 20 ? 20 : 40) + ".yaml",
                    &model);
  if (markers > 40) {
    const std::vector<Marker> base = model.markers();
    std::vector<Marker> centres = base;
    if (markers > 160) {
      // A second family of clusters around centres 12 cm from the base.
      model.ClearMarkers();
      for (const Marker& m : base) model.AddMarker(m);
      centres.clear();
      AddCopies(base, 1, 0.12, "_c", rng, &model);
      for (int m = static_cast<int>(base.size()); m < model.num_markers(); ++m) {
        centres.push_back(model.marker(m));
      }
    }
    const int per_cluster = std::min(markers, 160) / 40;
    AddCopies(base, per_cluster - 1, 0.04, "_", rng, &model);
    if (markers > 160) AddCopies(centres, per_cluster - 1, 0.04, "_", rng, &model);
  }
  return model;
}

// One subject's motion in `model` (its markers' positions per frame).
Eigen::MatrixXd BenchMotion(const Model& model, const Eigen::Vector3d& centre, uint64_t seed) {
  ProceduralMotionOptions motion;
  motion.duration_s = kDurationS;
  motion.centre = centre;
  motion.seed = seed;
  return ProceduralMotion(model, motion);
}

// Frames of one or more subjects (their markers numbered one after the
// other), with noise and ghosts, shuffled.
void MakeFrames(const std::vector<const Model*>& models,
                const std::vector<Eigen::MatrixXd>& motions, std::mt19937_64* rng, Trial* trial) {
  int total_markers = 0;
  for (const Model* m : models) total_markers += m->num_markers();
  std::normal_distribution<double> noise(0.0, kNoiseM);
  std::poisson_distribution<int> ghosts(kGhostRate * total_markers);
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int t = 0; t < motions[0].rows(); ++t) {
    std::vector<std::pair<Eigen::Vector3d, int>> frame;
    int first = 0;
    for (size_t s = 0; s < models.size(); ++s) {
      KinematicsData data(*models[s]);
      ForwardKinematics(*models[s], motions[s].row(t).transpose(), &data);
      for (int m = 0; m < models[s]->num_markers(); ++m) {
        frame.push_back(
            {data.marker_in_world[m] + Eigen::Vector3d(noise(*rng), noise(*rng), noise(*rng)),
             first + m});
      }
      first += models[s]->num_markers();
    }
    for (int g = ghosts(*rng); g > 0; --g) {
      frame.push_back(
          {Eigen::Vector3d(3 * uniform(*rng) - 1.5, 3 * uniform(*rng) - 1.5, 2 * uniform(*rng)),
           -1});
    }
    std::shuffle(frame.begin(), frame.end(), *rng);
    trial->points.emplace_back();
    trial->point_marker.emplace_back();
    for (const auto& [x, m] : frame) {
      trial->points.back().push_back(x);
      trial->point_marker.back().push_back(m);
    }
    trial->max_points = std::max<int>(trial->max_points, static_cast<int>(frame.size()));
  }
}

Trial MakeTrial(const std::string& name, int markers) {
  Trial trial;
  std::mt19937_64 rng(11);
  trial.model = BenchModel(name, markers, &rng);
  const Eigen::MatrixXd q = BenchMotion(trial.model, Eigen::Vector3d::Zero(), 1);
  trial.start = q.row(0).transpose();
  MakeFrames({&trial.model}, {q}, &rng, &trial);
  return trial;
}

const Trial& CachedTrial(const std::string& name, int markers) {
  static std::map<std::pair<std::string, int>, Trial> trials;
  const auto key = std::make_pair(name, markers);
  auto it = trials.find(key);
  if (it == trials.end()) it = trials.emplace(key, MakeTrial(name, markers)).first;
  return it->second;
}

// One frame's labels, written by Tracker::Step.
struct FrameOutputs {
  explicit FrameOutputs(const Model& model)
      : point_of_marker(model.num_markers()),
        flags(model.num_markers()),
        confidence(model.num_markers()),
        q(model.num_dof()),
        view{point_of_marker.data(), flags.data(), confidence.data(), q.data()} {}
  std::vector<int32_t> point_of_marker;
  std::vector<uint8_t> flags;
  std::vector<float> confidence;
  std::vector<double> q;
  FrameLabelsView view;
};

// Labels scored against the trial's truth.
struct LabelCount {
  int64_t frames = 0, correct = 0, wrong = 0, marker_frames = 0;
  // Frame t's labels of one subject, whose markers are the trial's first..
  void Add(const Trial& trial, size_t t, const std::vector<int32_t>& point_of_marker, int first) {
    const int M = static_cast<int>(point_of_marker.size());
    for (int m = 0; m < M; ++m) {
      const int p = point_of_marker[m];
      if (p >= 0) (trial.point_marker[t][p] == first + m ? correct : wrong) += 1;
    }
    marker_frames += M;
  }
  void Report(benchmark::State* state) const {
    state->counters["frames/s"] =
        benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
    state->counters["labeled"] = static_cast<double>(correct) / std::max<int64_t>(1, marker_frames);
    state->counters["wrong"] = static_cast<double>(wrong);
  }
};

// Per-phase microseconds per frame.
void PhaseCounters(const TrackerTimings& t, benchmark::State* state) {
  const double per_frame = 1e6 / std::max<int64_t>(1, t.frames);
  state->counters["us_predict"] = t.predict_label * per_frame;
  state->counters["us_solve"] = t.solve_refine * per_frame;
  state->counters["us_swaps"] = t.swaps * per_frame;
  state->counters["us_verify"] = t.verify * per_frame;
  state->counters["us_extend"] = t.extend * per_frame;
  state->counters["us_output"] = t.output * per_frame;
}

const char* const kDofModels[] = {"human20", "human34", "human41", "human115"};

void TrackTrial(benchmark::State& state, const Trial& trial, AssignmentMethod method) {
  const int M = trial.model.num_markers();
  TrackerOptions options;
  options.assignment = method;
  Tracker tracker(trial.model, options, trial.max_points);
  FrameOutputs out(trial.model);
  const FrameLabelsView& view = out.view;
  const std::vector<int32_t>& point_of_marker = out.point_of_marker;
  LabelCount count;
  tracker.ResetTimings();
  for (auto _ : state) {
    tracker.Start(trial.start);
    for (size_t t = 0; t < trial.points.size(); ++t) {
      tracker.Step(trial.points[t].data(), static_cast<int>(trial.points[t].size()), view);
      count.Add(trial, t, point_of_marker, 0);
    }
    count.frames += static_cast<int64_t>(trial.points.size());
  }
  count.Report(&state);
  state.counters["markers"] = M;
  state.counters["dof"] = trial.model.num_dof();
  PhaseCounters(tracker.timings(), &state);
}

void BM_Track(benchmark::State& state, AssignmentMethod method) {
  TrackTrial(state, CachedTrial("human41", static_cast<int>(state.range(0))), method);
}

void BM_TrackDof(benchmark::State& state) {
  TrackTrial(state, CachedTrial(kDofModels[state.range(0)], 40), AssignmentMethod::kExact);
}

// Two human41/40 subjects walking circles 1.4 m apart; each tracker labels
// its own subject among all the frame's points (the other's markers are
// ghosts to it).
void BM_TwoSubjects(benchmark::State& state) {
  static const struct Scene {
    Trial trial;  // points of both; markers 0..39 the first subject's
    Model second;
    Eigen::VectorXd start_second;
  } scene = [] {
    Scene s;
    std::mt19937_64 rng(11);
    s.trial.model = BenchModel("human41", 40, &rng);
    s.second = s.trial.model;
    const Eigen::MatrixXd q1 = BenchMotion(s.trial.model, Eigen::Vector3d(-0.7, 0, 0), 1);
    const Eigen::MatrixXd q2 = BenchMotion(s.second, Eigen::Vector3d(0.7, 0, 0), 2);
    s.trial.start = q1.row(0).transpose();
    s.start_second = q2.row(0).transpose();
    MakeFrames({&s.trial.model, &s.second}, {q1, q2}, &rng, &s.trial);
    return s;
  }();
  const Trial& trial = scene.trial;
  const int M = trial.model.num_markers();
  TrackerOptions options;
  Tracker first(trial.model, options, trial.max_points);
  Tracker second(scene.second, options, trial.max_points);
  FrameOutputs out(trial.model);
  const FrameLabelsView& view = out.view;
  const std::vector<int32_t>& point_of_marker = out.point_of_marker;
  LabelCount count;
  for (auto _ : state) {
    first.Start(trial.start);
    second.Start(scene.start_second);
    for (size_t t = 0; t < trial.points.size(); ++t) {
      for (int s = 0; s < 2; ++s) {
        (s == 0 ? first : second)
            .Step(trial.points[t].data(), static_cast<int>(trial.points[t].size()), view);
        count.Add(trial, t, point_of_marker, s * M);
      }
    }
    count.frames += static_cast<int64_t>(trial.points.size());
  }
  count.Report(&state);
  state.counters["markers"] = 2 * M;
}

BENCHMARK_CAPTURE(BM_Track, exact, AssignmentMethod::kExact)
    ->Arg(20)
    ->Arg(40)
    ->Arg(80)
    ->Arg(160)
    ->Arg(320)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Track, local, AssignmentMethod::kLocalExchange)
    ->Arg(20)
    ->Arg(40)
    ->Arg(80)
    ->Arg(160)
    ->Arg(320)
    ->Unit(benchmark::kMicrosecond);
// Arg: the model, kDofModels[i].
BENCHMARK(BM_TrackDof)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TwoSubjects)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mc

BENCHMARK_MAIN();
