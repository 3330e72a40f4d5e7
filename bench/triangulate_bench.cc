// mc-triangulate's per-frame core against a brute-force baseline, on one
// core, for 20 to 320 markers in the 10-camera studio (models/studio10.yaml).
//
// The first row is the virtual studio's default trial (mc-synth in-process:
// human41 with 40 markers moving, body occlusion, merged blobs, 0.05 px
// noise, 300 frames). The others are synthesized here: markers uniformly at random in the capture
// volume (5 cm from its faces), each view kept with probability 0.7 (a
// stand-in for occlusion by the body), projected through the calibration
// with 0.05 px centroid noise, blob radius from a 14 mm marker, blobs in
// raster order as a detector reports them. The ray limits are those
// mc-triangulate estimates from these frames (TriangulateCentroids'
// EstimateCameraNoise with the default --outlier-sigmas 4).
//
// Both methods run the same acceptance (virtual markers gathering rays,
// refinement, selection, ghost test); they differ in how candidate pairs of
// rays are found: epipolar bands (PairSearch::kEpipolar, the tool's) or every
// pair of rays of different cameras (PairSearch::kBruteForce).
//
//   build/bin/triangulate_bench                 # the table (and Google Benchmark's lines)
//   build/bin/triangulate_bench --benchmark_repetitions=3   # the fastest of 3 per row
//   build/bin/triangulate_bench --benchmark_filter=Epipolar/40

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "formats/calibration/calibration_file.h"
#include "formats/stage/centroids_file.h"
#include "tools/mc-synth/synth.h"
#include "tools/mc-triangulate/frame_triangulator.h"
#include "tools/mc-triangulate/triangulate.h"

namespace mc {
namespace {

constexpr int kMarkerCounts[] = {20, 40, 80, 160, 320};
constexpr int kFramesPerScene = 64;
constexpr double kNoisePx = 0.05;
constexpr double kVisibility = 0.7;
constexpr double kMarkerRadiusM = 0.007;

struct Scene {
  std::unique_ptr<TriangulationRig> rig;
  // The same with the search bounded by the volume itself (no margin).
  std::unique_ptr<TriangulationRig> rig_inside_only;
  // The noise estimate's: the tool's limit for every camera, no search
  // farther out (its virtual markers are what the writing pass replays).
  std::unique_ptr<TriangulationRig> noise_rig;
  CentroidsData centroids;  // the frames, as a centroids file would hold them
  std::vector<std::vector<std::span<const Centroid>>> spans;  // per frame, per camera
};

// The ray limits mc-triangulate would use on these centroids, and the rig.
void FinishScene(const Calibration& calibration, PairSearch search, Scene* scene) {
  TriangulateOptions options;  // the tool's defaults
  options.pair_search = search;
  TriangulationParams params = options.Params(calibration);
  TriangulationParams noise_params = params;
  noise_params.count_farther_out = false;
  scene->noise_rig = std::make_unique<TriangulationRig>(calibration.cameras, noise_params);
  const std::vector<double> noise_px =
      EstimateCameraNoise(TriangulationRig(calibration.cameras, params), scene->centroids, 1);
  for (size_t c = 0; c < calibration.cameras.size(); ++c) {
    params.camera_max_residual_px.push_back(
        std::isnan(noise_px[c])
            ? options.max_residual_px
            : std::clamp(options.outlier_sigma * noise_px[c], 0.05, options.max_residual_px));
  }
  scene->rig = std::make_unique<TriangulationRig>(calibration.cameras, params);
  params.search_margin_m = 0;
  scene->rig_inside_only = std::make_unique<TriangulationRig>(calibration.cameras, params);
  const int64_t frames = scene->centroids.num_frames();
  scene->spans.resize(frames);
  for (int64_t f = 0; f < frames; ++f) {
    for (size_t c = 0; c < calibration.cameras.size(); ++c) {
      scene->spans[f].push_back(scene->centroids.Range(f, static_cast<int>(c)));
    }
  }
}

// The virtual studio's default trial (mc-synth: human41, 40 markers, body
// occlusion, 0.05 px noise, merges), 10 s.
Scene MakeStudioScene(PairSearch search) {
  SynthOptions synth;
  synth.duration_s = 10;
  synth.centroids_path = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") +
                         "/triangulate_bench_studio.c2d.h5";
  RunSynth(synth);
  Scene scene;
  scene.centroids = ReadCentroidsFile(synth.centroids_path);
  std::remove(synth.centroids_path.c_str());
  FinishScene(ParseCalibrationYaml(scene.centroids.trial.calibration_yaml, "studio"), search,
              &scene);
  return scene;
}

Scene MakeScene(int markers, PairSearch search) {
  const Calibration calibration = ReadCalibrationFile(MC_MODELS_DIR "/studio10.yaml");
  const int C = static_cast<int>(calibration.cameras.size());
  Scene scene;
  CentroidsData& data = scene.centroids;
  data.trial.frame_rate_hz = 30;
  for (const Camera& camera : calibration.cameras) {
    data.camera_ids.push_back(camera.id);
    data.image_sizes.push_back({camera.width, camera.height});
  }
  data.offsets.push_back(0);
  std::mt19937_64 rng(1000 + markers);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::normal_distribution<double> noise(0, kNoisePx);
  const Eigen::Vector3d lo = calibration.volume_min + Eigen::Vector3d::Constant(0.05);
  const Eigen::Vector3d hi = calibration.volume_max - Eigen::Vector3d::Constant(0.05);
  std::vector<Eigen::Vector3d> points(markers);
  for (int f = 0; f < kFramesPerScene; ++f) {
    data.trial.frame_index.push_back(f);
    for (Eigen::Vector3d& x : points) {
      for (int k = 0; k < 3; ++k) x[k] = lo[k] + uniform(rng) * (hi[k] - lo[k]);
    }
    for (int c = 0; c < C; ++c) {
      const Camera& camera = calibration.cameras[c];
      std::vector<Centroid> blobs;
      for (const Eigen::Vector3d& x : points) {
        const bool visible = uniform(rng) < kVisibility;
        Eigen::Vector2d pixel;
        if (!visible || !ProjectToPixel(camera, x, &pixel)) continue;
        pixel += Eigen::Vector2d(noise(rng), noise(rng));
        if (!camera.InImage(pixel)) continue;
        const double depth = (camera.camera_from_world() * x).z();
        Centroid blob;
        blob.x = static_cast<float>(pixel.x());
        blob.y = static_cast<float>(pixel.y());
        blob.radius = static_cast<float>(camera.intrinsics.fx * kMarkerRadiusM / depth);
        blob.area = static_cast<float>(M_PI * blob.radius * blob.radius);
        blob.roundness = 1;
        blobs.push_back(blob);
      }
      std::sort(blobs.begin(), blobs.end(), [](const Centroid& a, const Centroid& b) {
        return std::make_pair(a.y, a.x) < std::make_pair(b.y, b.x);
      });
      data.centroids.insert(data.centroids.end(), blobs.begin(), blobs.end());
      data.offsets.push_back(static_cast<int64_t>(data.centroids.size()));
      data.status.push_back(static_cast<uint8_t>(FrameStatus::kOk));
    }
  }
  FinishScene(calibration, search, &scene);
  return scene;
}

const Scene& GetScene(int markers, PairSearch search) {
  static std::map<std::pair<int, int>, Scene> scenes;
  const auto key = std::make_pair(markers, static_cast<int>(search));
  auto it = scenes.find(key);
  if (it == scenes.end()) {
    it = scenes.emplace(key, markers == 0 ? MakeStudioScene(search) : MakeScene(markers, search))
             .first;
  }
  return it->second;
}

// `replay`: mc-triangulate's writing pass, replaying the virtual markers the
// noise estimate's pass recorded on each frame (the same points).
void BM_Triangulate(benchmark::State& state, PairSearch search, bool count_outside = true,
                    bool replay = false) {
  const int markers = static_cast<int>(state.range(0));
  const Scene& scene = GetScene(markers, search);
  const TriangulationRig& rig = count_outside ? *scene.rig : *scene.rig_inside_only;
  TriangulationWorkspace workspace;
  FramePoints out;
  FrameCounts counts;
  std::vector<VirtualMarkerRecord> records(replay ? scene.spans.size() : 0);
  for (size_t f = 0; f < scene.spans.size(); ++f) {  // grow the workspace (and record)
    if (replay) {
      TriangulateFrame(*scene.noise_rig, scene.spans[f], {}, &workspace, &out, &records[f],
                       nullptr);
    } else {
      TriangulateFrame(rig, scene.spans[f], &workspace, &out);
    }
  }
  const int64_t frames = static_cast<int64_t>(scene.spans.size());
  int64_t frame = 0;
  for (auto _ : state) {
    const int64_t f = frame % frames;
    TriangulateFrame(rig, scene.spans[f], {}, &workspace, &out, nullptr,
                     replay ? &records[f] : nullptr);
    benchmark::DoNotOptimize(out.points.data());
    counts.Add(out.counts);
    ++frame;
  }
  state.counters["points"] = static_cast<double>(counts.points) / frame;
  state.counters["rays"] = static_cast<double>(counts.rays) / frame;
  state.counters["pair_tests"] = static_cast<double>(counts.pair_tests) / frame;
}

void BM_Epipolar(benchmark::State& state) { BM_Triangulate(state, PairSearch::kEpipolar); }
void BM_BruteForce(benchmark::State& state) { BM_Triangulate(state, PairSearch::kBruteForce); }
void BM_EpipolarInsideOnly(benchmark::State& state) {
  BM_Triangulate(state, PairSearch::kEpipolar, false);
}
// Compare BM_Epipolar: the same frames and limits searched alone.
void BM_EpipolarReplayed(benchmark::State& state) {
  BM_Triangulate(state, PairSearch::kEpipolar, true, true);
}

// 0 stands for the virtual studio's trial (40 markers on a moving body).
void Sizes(benchmark::internal::Benchmark* b) {
  b->Arg(0);
  for (int markers : kMarkerCounts) b->Arg(markers);
  b->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_Epipolar)->Apply(Sizes);
BENCHMARK(BM_BruteForce)->Apply(Sizes);
BENCHMARK(BM_EpipolarInsideOnly)->Apply(Sizes);
BENCHMARK(BM_EpipolarReplayed)->Arg(0)->Arg(40)->Unit(benchmark::kMicrosecond);

// Keeps each run's CPU time per frame (µs) and counters for the table.
class Collector : public benchmark::ConsoleReporter {
 public:
  struct Result {
    double us = NAN;
    double points = NAN, rays = NAN, pair_tests = NAN;
  };
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.error_occurred || run.run_type != Run::RT_Iteration) continue;
      const std::string name = run.benchmark_name();
      const size_t slash = name.find('/');
      if (slash == std::string::npos) continue;
      Result& r = results[name.substr(0, slash)][std::stoi(name.substr(slash + 1))];
      // With --benchmark_repetitions the fastest repetition (the least
      // disturbed by other work on the machine).
      const double us = run.GetAdjustedCPUTime();
      if (!(us >= r.us)) r.us = us;
      r.points = run.counters.at("points");
      r.rays = run.counters.at("rays");
      r.pair_tests = run.counters.at("pair_tests");
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, std::map<int, Result>> results;
};

// How many points the two methods find alike (same rays) over a scene.
double Agreement(int markers) {
  const Scene& fast = GetScene(markers, PairSearch::kEpipolar);
  const Scene& brute = GetScene(markers, PairSearch::kBruteForce);
  TriangulationWorkspace workspace;
  FramePoints a, b;
  int64_t same = 0, total = 0;
  for (size_t f = 0; f < fast.spans.size(); ++f) {
    TriangulateFrame(*fast.rig, fast.spans[f], &workspace, &a);
    TriangulateFrame(*brute.rig, brute.spans[f], &workspace, &b);
    std::vector<std::vector<std::pair<int, int>>> sets_b;
    for (const TriangulatedPoint& p : b.points) {
      std::vector<std::pair<int, int>> set;
      for (int r = p.ray_begin; r < p.ray_begin + p.ray_count; ++r) {
        set.emplace_back(b.rays[r].camera, b.rays[r].centroid);
      }
      std::sort(set.begin(), set.end());
      sets_b.push_back(set);
    }
    total += static_cast<int64_t>(std::max(a.points.size(), b.points.size()));
    for (const TriangulatedPoint& p : a.points) {
      std::vector<std::pair<int, int>> set;
      for (int r = p.ray_begin; r < p.ray_begin + p.ray_count; ++r) {
        set.emplace_back(a.rays[r].camera, a.rays[r].centroid);
      }
      std::sort(set.begin(), set.end());
      same += std::find(sets_b.begin(), sets_b.end(), set) != sets_b.end();
    }
  }
  return total > 0 ? static_cast<double>(same) / total : 1.0;
}

std::string Fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", digits, value);
  return text;
}

double Exponent(const std::map<int, Collector::Result>& r, int from, int to) {
  if (!r.count(from) || !r.count(to)) return NAN;
  return std::log(r.at(to).us / r.at(from).us) / std::log(static_cast<double>(to) / from);
}

void PrintTable(const Collector& collector) {
  const auto epipolar = collector.results.find("BM_Epipolar");
  const auto brute = collector.results.find("BM_BruteForce");
  if (epipolar == collector.results.end()) return;
  std::string table =
      "\nmc-triangulate per frame, one core, 10 cameras (studio10), 0.05 px noise, 70 % of views "
      "visible\n"
      "| markers | rays | points | epipolar µs/frame | brute force µs/frame | brute / epipolar | "
      "pair tests epipolar / brute | same points |\n"
      "|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& [markers, e] : epipolar->second) {
    const bool has_brute = brute != collector.results.end() && brute->second.count(markers);
    const Collector::Result b = has_brute ? brute->second.at(markers) : Collector::Result();
    table += "| " + (markers == 0 ? std::string("studio (40)") : std::to_string(markers)) + " | " +
             Fixed(e.rays, 0) + " | " + Fixed(e.points, 1) + " | " + Fixed(e.us, 1) + " | " +
             (has_brute ? Fixed(b.us, 0) : "-") + " | " +
             (has_brute ? Fixed(b.us / e.us, 1) + "×" : "-") + " | " + Fixed(e.pair_tests, 0) +
             " / " + (has_brute ? Fixed(b.pair_tests, 0) : "-") + " | " +
             (has_brute ? Fixed(100 * Agreement(markers), 1) + " %" : "-") + " |\n";
  }
  const auto inside_only = collector.results.find("BM_EpipolarInsideOnly");
  if (inside_only != collector.results.end()) {
    table += "cost of the search margin beyond the volume (epipolar, default margin / none):";
    for (const auto& [markers, e] : epipolar->second) {
      if (!inside_only->second.count(markers)) continue;
      table += " " + (markers == 0 ? std::string("studio") : std::to_string(markers)) + " " +
               Fixed(e.us / inside_only->second.at(markers).us, 3) + "×";
    }
    table += "\n";
  }
  const auto replayed = collector.results.find("BM_EpipolarReplayed");
  if (replayed != collector.results.end()) {
    table +=
        "the writing pass replaying the noise pass's virtual markers (epipolar alone / "
        "replayed, µs/frame):";
    for (const auto& [markers, e] : epipolar->second) {
      if (!replayed->second.count(markers)) continue;
      const double us = replayed->second.at(markers).us;
      table += " " + (markers == 0 ? std::string("studio") : std::to_string(markers)) + " " +
               Fixed(e.us, 1) + " / " + Fixed(us, 1) + " (" + Fixed(e.us / us, 2) + "×)";
    }
    table += "\n";
  }
  table += "growth exponent of µs/frame from 40 to 320 markers: epipolar " +
           Fixed(Exponent(epipolar->second, 40, 320), 2);
  if (brute != collector.results.end()) {
    table += ", brute force " + Fixed(Exponent(brute->second, 40, 320), 2);
  }
  table += "\nper step (epipolar):";
  int previous = -1;
  for (const auto& [markers, e] : epipolar->second) {
    if (markers == 0) continue;
    if (previous > 0) {
      table += " " + std::to_string(previous) + "->" + std::to_string(markers) + " " +
               Fixed(Exponent(epipolar->second, previous, markers), 2);
    }
    previous = markers;
  }
  std::printf("%s\n", table.c_str());
}

}  // namespace
}  // namespace mc

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  mc::Collector collector;
  benchmark::RunSpecifiedBenchmarks(&collector);
  mc::PrintTable(collector);
  benchmark::Shutdown();
  return 0;
}
