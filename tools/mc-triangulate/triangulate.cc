#include "tools/mc-triangulate/triangulate.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"
#include "core/util/statistics.h"
#include "core/util/std_streams.h"
#include "formats/stage/stage_provenance.h"

namespace mc {
namespace {

std::string Name(const std::string& path, const std::string& fallback) {
  return path.empty() ? fallback : path;
}

std::string CalibrationName(const TriangulateOptions& options) {
  return options.calibration_path.empty() ? Name(options.input_path, "centroids") + ": /calibration"
                                          : options.calibration_path;
}

std::string FormatVector(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw InputError(path, "", "cannot read the file", "check that it is readable");
  return text.str();
}

bool SamePath(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec)) {
    return std::filesystem::equivalent(a, b, ec);
  }
  return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

}  // namespace

void TriangulateOptions::Validate() const {
  if (input_path.empty()) throw OptionsError("the input centroids file is missing");
  if (output_path.empty()) throw OptionsError("-o/--output must name the points file to write");
  // "-" in and out is stdin to stdout, not one file.
  if (!IsStdStreamPath(input_path) && SamePath(input_path, output_path)) {
    throw OptionsError("-o/--output must differ from the input (" + input_path +
                       "): inputs are never modified");
  }
  if (min_cameras < 2) {
    throw OptionsError("--min-cameras must be >= 2 (one ray fixes no 3D point), not " +
                       std::to_string(min_cameras));
  }
  if (!(max_residual_px > 0) || !std::isfinite(max_residual_px)) {
    throw OptionsError("--max-residual-px must be a finite number > 0 px");
  }
  if (!(max_residual_mm >= 0) || !std::isfinite(max_residual_mm)) {
    throw OptionsError("--max-residual-mm must be a finite number >= 0 mm (0: the ray tolerance)");
  }
  if (!(ray_tolerance_mm > 0) || !std::isfinite(ray_tolerance_mm)) {
    throw OptionsError("--ray-tolerance-mm must be a finite number > 0 mm");
  }
  if (max_residual_mm > ray_tolerance_mm) {
    throw OptionsError("--max-residual-mm (" + std::to_string(max_residual_mm) +
                       ") must not exceed --ray-tolerance-mm (" + std::to_string(ray_tolerance_mm) +
                       "): rays farther than the tolerance never join a point");
  }
  if (volume_mode == VolumeMode::kGiven) {
    if (!volume_min.allFinite() || !volume_max.allFinite()) {
      throw OptionsError("--volume needs six finite numbers xmin,ymin,zmin,xmax,ymax,zmax (m)");
    }
    for (int k = 0; k < 3; ++k) {
      if (!(volume_min[k] < volume_max[k])) {
        throw OptionsError("--volume: min " + FormatVector(volume_min) + " must be below max " +
                           FormatVector(volume_max) + " in every axis");
      }
    }
  }
  if (!(outlier_sigma >= 0) || !std::isfinite(outlier_sigma)) {
    throw OptionsError("--outlier-sigmas must be a finite number >= 0 (0: off)");
  }
  if (threads < 1) throw OptionsError("--threads must be >= 1");
}

TriangulationParams TriangulateOptions::Params(const Calibration& calibration) const {
  TriangulationParams params;
  params.min_cameras = min_cameras;
  params.ray_tolerance_m = 1e-3 * ray_tolerance_mm;
  params.max_residual_px = max_residual_px;
  params.max_residual_m = 1e-3 * max_residual_mm;
  params.pair_search = pair_search;
  switch (volume_mode) {
    case VolumeMode::kCalibration:
      params.has_volume = calibration.has_capture_volume;
      params.volume_min = calibration.volume_min;
      params.volume_max = calibration.volume_max;
      break;
    case VolumeMode::kNone:
      params.has_volume = false;
      break;
    case VolumeMode::kGiven:
      params.has_volume = true;
      params.volume_min = volume_min;
      params.volume_max = volume_max;
      break;
  }
  return params;
}

void TriangulateSummary::Add(const FramePoints& frame) {
  ++frames;
  rays += frame.counts.rays;
  points += frame.counts.points;
  pair_tests += frame.counts.pair_tests;
  candidates += frame.counts.candidates;
  ghosts_dropped += frame.counts.ghosts_dropped;
  const int64_t outside = frame.counts.outside_volume;
  outside_volume += outside;
  frames_with_outside += outside > 0;
  if (outside > most_outside_in_frame) {
    most_outside_in_frame = outside;
    most_outside_frame = frames - 1;
  }
  for (const Eigen::Vector3d& x : frame.outside) {
    outside_min = outside_min.cwiseMin(x);
    outside_max = outside_max.cwiseMax(x);
  }
  rays_used += static_cast<int64_t>(frame.rays.size());
  for (const TriangulatedPoint& p : frame.points) {
    if (static_cast<int>(points_by_rays.size()) <= p.ray_count) {
      points_by_rays.resize(p.ray_count + 1, 0);
    }
    ++points_by_rays[p.ray_count];
  }
}

std::string TriangulateSummary::Report() const {
  std::ostringstream out;
  out << "mc-triangulate: " << frames << " frames, " << cameras << " cameras, " << centroids
      << " centroids (" << rays << " rays), " << missing_camera_frames
      << " missing camera-frames\n";
  out << "  points: " << points << " (" << std::fixed << std::setprecision(1)
      << (frames > 0 ? static_cast<double>(points) / frames : 0.0)
      << " per frame), rays used: " << rays_used << " of " << rays << "; by rays:";
  for (size_t k = 0; k < points_by_rays.size(); ++k) {
    if (points_by_rays[k] > 0) out << " " << k << ":" << points_by_rays[k];
  }
  out << "\n  candidates: " << candidates << " from " << pair_tests << " pair tests, "
      << ghosts_dropped << " ghosts dropped; ";
  if (has_volume) {
    out << outside_volume << " points outside the volume dropped (" << std::setprecision(2)
        << 100 * OutsideShare() << " %, in " << frames_with_outside << " frames)\n";
  } else {
    out << "no volume\n";
  }
  out << "  calibration: " << calibration_source << "\n";
  out << "  camera noise / ray limit (px):" << std::setprecision(3);
  for (size_t c = 0; c < camera_noise_px.size(); ++c) {
    out << " " << camera_noise_px[c] << "/" << camera_limit_px[c];
  }
  out << "\n";
  out << "  " << std::setprecision(3) << seconds << " s (" << std::setprecision(1)
      << (frames > 0 ? 1e6 * seconds / frames : 0.0) << " us per frame), noise estimate "
      << std::setprecision(3) << noise_seconds << " s";
  return out.str();
}

double TriangulateSummary::OutsideShare() const {
  const int64_t all = points + outside_volume;
  return all > 0 ? static_cast<double>(outside_volume) / all : 0.0;
}

std::string TriangulateSummary::VolumeWarning() const {
  if (outside_volume == 0) return "";
  if (OutsideShare() <= kOutsideWarnShare && most_outside_in_frame < kOutsideWarnPerFrame) {
    return "";
  }
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << outside_volume
      << " points lay outside the capture volume and were dropped (" << 100 * OutsideShare()
      << " % of the trial's points, in " << frames_with_outside << " of " << frames
      << " frames; frame row " << most_outside_frame << " lost " << most_outside_in_frame
      << "); they lay within " << FormatVector(outside_min) << " to " << FormatVector(outside_max)
      << " m. If the subject was there, triangulate again with --volume none or a larger box "
         "(--volume xmin,ymin,zmin,xmax,ymax,zmax), or enlarge capture_volume in the calibration";
  return out.str();
}

std::vector<Camera> MatchCameras(const CentroidsData& centroids, const std::string& centroids_name,
                                 const Calibration& calibration,
                                 const std::string& calibration_name,
                                 const TriangulationParams& params) {
  std::vector<Camera> cameras;
  for (int c = 0; c < centroids.num_cameras(); ++c) {
    const std::string& id = centroids.camera_ids[c];
    const int index = calibration.FindCamera(id);
    if (index < 0) {
      std::string known;
      for (const Camera& camera : calibration.cameras)
        known += (known.empty() ? "" : ", ") + camera.id;
      throw InputError(
          centroids_name, "/camera_ids",
          "camera '" + id + "' is not in the calibration " + calibration_name +
              " (its cameras: " + known + ")",
          "give the calibration of the rig that recorded this trial with --calibration");
    }
    const Camera& camera = calibration.cameras[index];
    const std::array<int, 2>& size = centroids.image_sizes[c];
    if (size[0] != camera.width || size[1] != camera.height) {
      throw InputError(centroids_name, "/image_size",
                       "camera '" + id + "' has " + std::to_string(size[0]) + "x" +
                           std::to_string(size[1]) + " px images but the calibration " +
                           calibration_name + " says " + std::to_string(camera.width) + "x" +
                           std::to_string(camera.height),
                       "calibrate the camera at the resolution it records, or give the matching "
                       "calibration with --calibration");
    }
    if (params.has_volume) {
      bool any_in_front = false;
      const Rigid3d camera_from_world = camera.camera_from_world();
      for (int corner = 0; corner < 8 && !any_in_front; ++corner) {
        const Eigen::Vector3d x((corner & 1) ? params.volume_max.x() : params.volume_min.x(),
                                (corner & 2) ? params.volume_max.y() : params.volume_min.y(),
                                (corner & 4) ? params.volume_max.z() : params.volume_min.z());
        any_in_front = (camera_from_world * x).z() > 0;
      }
      if (!any_in_front) {
        throw InputError(calibration_name, "camera '" + id + "'",
                         "the whole capture volume " + FormatVector(params.volume_min) + " to " +
                             FormatVector(params.volume_max) +
                             " lies behind the camera (it looks away from it)",
                         "check world_from_camera: the rotation's columns are the camera axes in "
                         "the world, the third is the optical axis; or check the volume");
      }
    }
    cameras.push_back(camera);
  }
  return cameras;
}

namespace {

// Runs TriangulateFrame on frames [0, num_frames) of `centroids` mapped by
// `frame_of` (frame k is centroids' frame frame_of(k)) with `threads`
// workers, a block at a time, and hands each block's results to `consume`
// in frame order. Block buffers are reused, so frames allocate nothing once
// the buffers have grown.
// `undistorted`: all centroids undistorted beforehand (UndistortCentroids),
// parallel to centroids.centroids, or empty. `records`: empty, or one per
// frame k of this pass to write its virtual markers into; `replays`: empty,
// or per frame of `centroids` the record of it to replay (or null).
template <typename FrameOf, typename Consume>
void ForEachFrame(const TriangulationRig& rig, const CentroidsData& centroids,
                  std::span<const UndistortedCentroid> undistorted, int64_t num_frames, int threads,
                  const FrameOf& frame_of, const Consume& consume, Progress* progress,
                  std::span<VirtualMarkerRecord> records = {},
                  std::span<const VirtualMarkerRecord* const> replays = {}) {
  const int num_cameras = centroids.num_cameras();
  const int workers = std::max(1, threads);
  std::vector<TriangulationWorkspace> workspaces(workers);
  std::vector<std::vector<std::span<const Centroid>>> spans(
      workers, std::vector<std::span<const Centroid>>(num_cameras));
  std::vector<std::vector<std::span<const UndistortedCentroid>>> undistorted_spans(
      workers,
      std::vector<std::span<const UndistortedCentroid>>(undistorted.empty() ? 0 : num_cameras));
  const int64_t block = std::max<int64_t>(256, 64 * workers);
  std::vector<FramePoints> results(std::min<int64_t>(block, std::max<int64_t>(num_frames, 1)));
  for (int64_t first = 0; first < num_frames; first += block) {
    const int64_t count = std::min(block, num_frames - first);
    ParallelFor(
        0, count, workers,
        [&](int64_t k, int worker) {
          const int64_t frame = frame_of(first + k);
          std::vector<std::span<const Centroid>>& frame_spans = spans[worker];
          for (int c = 0; c < num_cameras; ++c) {
            frame_spans[c] = centroids.Status(frame, c) == FrameStatus::kMissing
                                 ? std::span<const Centroid>()
                                 : centroids.Range(frame, c);
          }
          std::vector<std::span<const UndistortedCentroid>>& frame_undistorted =
              undistorted_spans[worker];
          for (int c = 0; c < static_cast<int>(frame_undistorted.size()); ++c) {
            // A missing camera-frame's span is empty and points nowhere.
            frame_undistorted[c] =
                frame_spans[c].empty()
                    ? std::span<const UndistortedCentroid>()
                    : undistorted.subspan(frame_spans[c].data() - centroids.centroids.data(),
                                          frame_spans[c].size());
          }
          TriangulateFrame(rig, frame_spans, frame_undistorted, &workspaces[worker], &results[k],
                           records.empty() ? nullptr : &records[first + k],
                           replays.empty() ? nullptr : replays[frame]);
          if (progress != nullptr) progress->Advance();
        },
        16);
    for (int64_t k = 0; k < count; ++k) consume(results[k]);
  }
}

constexpr int kNoiseMinRays = 4;      // points whose rays estimate the noise
constexpr int kNoiseMinSamples = 30;  // rays a camera needs for an estimate
// The outlier limit never goes below this (px): noise-free data would
// otherwise get a limit of ~0.
constexpr double kMinOutlierLimitPx = 0.05;

// Every centroid undistorted (parallel to centroids.centroids; a missing
// camera-frame's are left invalid), so that the noise estimate's pass and the
// one that writes undistort each centroid once.
std::vector<UndistortedCentroid> UndistortCentroids(const TriangulationRig& rig,
                                                    const CentroidsData& centroids, int threads) {
  std::vector<UndistortedCentroid> undistorted(centroids.centroids.size());
  const int num_cameras = centroids.num_cameras();
  ParallelFor(
      0, centroids.num_frames(), std::max(1, threads),
      [&](int64_t frame, int) {
        for (int c = 0; c < num_cameras; ++c) {
          if (centroids.Status(frame, c) == FrameStatus::kMissing) continue;
          const std::span<const Centroid> list = centroids.Range(frame, c);
          UndistortedCentroid* out =
              undistorted.data() + (list.data() - centroids.centroids.data());
          for (int k = 0; k < static_cast<int>(list.size()); ++k) {
            rig.UndistortCentroid(c, list[k].x, list[k].y, &out[k]);
          }
        }
      },
      64);
  return undistorted;
}

// The frames the noise estimate triangulates: up to max_frames spread over the
// trial; frame k of them is centroids' frame NoiseFrame(k, ...).
int64_t NoiseFrames(const CentroidsData& centroids, int64_t max_frames) {
  return std::min(centroids.num_frames(), max_frames);
}
int64_t NoiseFrame(int64_t k, int64_t count, int64_t total) {
  return count == total ? k : k * total / count;
}

// `records`: empty, or one per noise frame, to write its virtual markers.
std::vector<double> EstimateNoise(const TriangulationRig& rig, const CentroidsData& centroids,
                                  std::span<const UndistortedCentroid> undistorted, int threads,
                                  int64_t max_frames, std::span<VirtualMarkerRecord> records = {}) {
  const int64_t total = centroids.num_frames();
  const int64_t count = NoiseFrames(centroids, max_frames);
  std::vector<std::vector<double>> squares(rig.num_cameras());
  ForEachFrame(
      rig, centroids, undistorted, count, threads,
      [&](int64_t k) { return NoiseFrame(k, count, total); },
      [&](const FramePoints& frame) {
        for (const TriangulatedPoint& p : frame.points) {
          if (p.ray_count < kNoiseMinRays) continue;
          // A fitted residual is smaller than the error itself: 3 coordinates
          // fitted to 2n, so E|e|^2 = 2 s^2 (1 - 3 / 2n) on average.
          const double unbias = 1.0 / (1.0 - 1.5 / p.ray_count);
          for (int r = p.ray_begin; r < p.ray_begin + p.ray_count; ++r) {
            const double e = frame.rays[r].residual_px;
            squares[frame.rays[r].camera].push_back(e * e * unbias);
          }
        }
      },
      nullptr, records);
  std::vector<double> noise(rig.num_cameras(), std::nan(""));
  for (int c = 0; c < rig.num_cameras(); ++c) {
    std::vector<double>& v = squares[c];
    if (static_cast<int>(v.size()) < kNoiseMinSamples) continue;
    noise[c] = std::sqrt(MedianInPlace(std::span<double>(v)) / std::log(4.0));
  }
  return noise;
}

}  // namespace

std::vector<double> EstimateCameraNoise(const TriangulationRig& rig, const CentroidsData& centroids,
                                        int threads, int64_t max_frames) {
  return EstimateNoise(rig, centroids, {}, threads, max_frames);
}

PointsData TriangulateCentroids(const CentroidsData& centroids, const Calibration& calibration,
                                const TriangulateOptions& options, TriangulateSummary* summary) {
  MC_CHECK(summary != nullptr) << "TriangulateCentroids needs a summary";
  TriangulationParams params = options.Params(calibration);
  const std::string calibration_name = CalibrationName(options);
  const std::vector<Camera> cameras = MatchCameras(centroids, Name(options.input_path, "centroids"),
                                                   calibration, calibration_name, params);
  const int num_cameras = centroids.num_cameras();
  const int64_t num_frames = centroids.num_frames();
  *summary = TriangulateSummary();
  summary->cameras = num_cameras;
  summary->centroids = static_cast<int64_t>(centroids.centroids.size());
  summary->has_volume = params.has_volume;
  summary->calibration_source = calibration_name;
  for (uint8_t status : centroids.status) {
    summary->missing_camera_frames += status == static_cast<uint8_t>(FrameStatus::kMissing);
  }
  auto start = std::chrono::steady_clock::now();
  std::vector<UndistortedCentroid> undistorted;
  std::vector<VirtualMarkerRecord> noise_records;
  std::vector<const VirtualMarkerRecord*> replays;  // per frame, or empty
  summary->camera_noise_px.assign(num_cameras, std::nan(""));
  summary->camera_limit_px.assign(num_cameras, options.max_residual_px);
  if (options.outlier_sigma > 0) {
    // The points outside the volume are counted in the pass that writes.
    TriangulationParams noise_params = params;
    noise_params.count_farther_out = false;
    const TriangulationRig noise_rig(cameras, noise_params);
    // The undistortion depends on the cameras only: the noise estimate's is
    // the writing pass's too.
    undistorted = UndistortCentroids(noise_rig, centroids, options.threads);
    // Its frames' virtual markers, which the writing pass replays
    // (VirtualMarkerRecord: the rigs differ in the residual limits only).
    noise_records.resize(NoiseFrames(centroids, kNoiseMaxFrames));
    summary->camera_noise_px = EstimateNoise(noise_rig, centroids, undistorted, options.threads,
                                             kNoiseMaxFrames, noise_records);
    replays.assign(num_frames, nullptr);
    for (int64_t k = 0; k < static_cast<int64_t>(noise_records.size()); ++k) {
      replays[NoiseFrame(k, static_cast<int64_t>(noise_records.size()), num_frames)] =
          &noise_records[k];
    }
    for (int c = 0; c < num_cameras; ++c) {
      const double noise = summary->camera_noise_px[c];
      if (std::isnan(noise)) {
        MC_LOG(kDebug) << "camera " << centroids.camera_ids[c]
                       << ": too few rays to estimate its noise; its rays are limited to "
                       << options.max_residual_px << " px";
        continue;
      }
      if (options.outlier_sigma * noise > options.max_residual_px) {
        MC_LOG(kWarning) << "camera " << centroids.camera_ids[c] << ": reprojection noise " << noise
                         << " px; " << options.outlier_sigma
                         << " times that exceeds --max-residual-px " << options.max_residual_px
                         << ", which then limits its rays (is its calibration off?)";
      }
      summary->camera_limit_px[c] =
          std::clamp(options.outlier_sigma * noise, kMinOutlierLimitPx, options.max_residual_px);
    }
    params.camera_max_residual_px = summary->camera_limit_px;
    const auto now = std::chrono::steady_clock::now();
    summary->noise_seconds = std::chrono::duration<double>(now - start).count();
    start = now;
  }
  const TriangulationRig rig(cameras, params);
  if (undistorted.empty()) undistorted = UndistortCentroids(rig, centroids, options.threads);

  PointsData points;
  points.trial = centroids.trial;
  points.camera_ids = centroids.camera_ids;
  points.offsets.reserve(num_frames + 1);
  points.offsets.push_back(0);
  points.ray_offsets.push_back(0);
  if (params.has_volume) points.outside_volume.reserve(num_frames);
  Progress progress("triangulating", num_frames);
  ForEachFrame(
      rig, centroids, undistorted, num_frames, options.threads, [](int64_t k) { return k; },
      [&](const FramePoints& frame) {
        summary->Add(frame);
        for (const TriangulatedPoint& p : frame.points) {
          points.position.push_back(p.position);
          points.residual_px.push_back(static_cast<float>(p.residual_px));
          points.ray_distance_m.push_back(static_cast<float>(p.ray_distance_m));
          for (int r = p.ray_begin; r < p.ray_begin + p.ray_count; ++r) {
            points.ray_camera.push_back(frame.rays[r].camera);
            points.ray_centroid.push_back(frame.rays[r].centroid);
          }
          points.ray_offsets.push_back(static_cast<int64_t>(points.ray_camera.size()));
        }
        points.offsets.push_back(static_cast<int64_t>(points.position.size()));
        if (params.has_volume) {
          points.outside_volume.push_back(static_cast<int32_t>(frame.counts.outside_volume));
        }
      },
      &progress, {}, replays);
  summary->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string warning = summary->VolumeWarning();
  if (!warning.empty()) {
    MC_LOG(kWarning) << Name(options.input_path, "centroids") << ": " << warning;
  }
  return points;
}

TriangulateSummary RunTriangulate(const TriangulateOptions& options) {
  options.Validate();
  // Triangulation uses each centroid's position and radius only.
  const CentroidsData centroids =
      ReadCentroidsFile(options.input_path, CentroidFields::kPositionAndRadius);
  Calibration calibration;
  std::string calibration_text;
  if (!options.calibration_path.empty()) {
    calibration = ReadCalibrationFile(options.calibration_path);
    calibration_text = ReadTextFile(options.calibration_path);
  } else if (centroids.trial.calibration_yaml.empty()) {
    throw InputError(options.input_path, "/calibration", "the file carries no calibration",
                     "give the rig's calibration with --calibration");
  } else {
    calibration = ParseCalibrationYaml(centroids.trial.calibration_yaml, CalibrationName(options));
  }
  TriangulateSummary summary;
  PointsData points = TriangulateCentroids(centroids, calibration, options, &summary);
  // The calibration used goes forward as its text, comments and all.
  if (!options.calibration_path.empty()) points.trial.calibration_yaml = calibration_text;

  Provenance provenance =
      StageProvenance("mc-triangulate", options.command_line,
                      {options.input_path, options.calibration_path}, {options.input_path});
  const std::string volume_warning = summary.VolumeWarning();
  if (!volume_warning.empty()) provenance.notes.push_back("warning: " + volume_warning);
  WritePointsFile(options.output_path, points, provenance);
  return summary;
}

}  // namespace mc
