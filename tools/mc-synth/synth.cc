#include "tools/mc-synth/synth.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>

#include "core/kinematics/kinematics.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"
#include "formats/calibration/calibration_file.h"
#include "formats/calibration/floor_file.h"
#include "formats/calibration/wand_file.h"
#include "formats/hdf5/chunk_compression.h"
#include "formats/hdf5/lz4_chunk.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/frames_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/stage_provenance.h"
#include "formats/stage/truth.h"
#include "formats/subject/bvh.h"
#include "formats/subject/model_file.h"
#include "tools/mc-synth/placement.h"
#include "tools/mc-synth/retarget.h"
#include "tools/mc-synth/static_markers.h"
#include "tools/mc-synth/wand_wave.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

struct Subject {
  Model model;
  Eigen::MatrixXd motion;  // frames x DOF at the studio rate
  bool placed = false;     // a recorded motion, placed in the volume
  PlacementSummary placement;
};

Subject LoadSubject(const SynthOptions& options, double rate_hz, const Eigen::Vector3d& volume_min,
                    const Eigen::Vector3d& volume_max) {
  Subject subject;
  if (!options.wand.empty()) {
    const Wand wand = ReadWandFile(options.wand);
    subject.model = WandModel(wand);
    WandWaveOptions wave;
    wave.volume_min = volume_min;
    wave.volume_max = volume_max;
    wave.duration_s = options.duration_s;
    wave.frame_rate_hz = rate_hz;
    wave.wand_length_m = wand.length_m();
    wave.seed = options.studio.seed;
    subject.motion = WandWaveMotion(wave);
    return subject;
  }
  if (!options.static_markers.empty()) {
    subject.model = StaticMarkersModel(ReadFloorFile(options.static_markers));
    const int frames = std::max(1, static_cast<int>(std::lround(options.duration_s * rate_hz)));
    subject.motion = Eigen::MatrixXd::Zero(frames, subject.model.num_dof());
    return subject;
  }
  const std::string model_path = ResolveModelsPath(options.model);
  const bool from_bvh = EndsWith(model_path, ".bvh") || EndsWith(model_path, ".BVH");
  BvhFile bvh;
  if (from_bvh) {
    bvh = ReadBvhFile(model_path);
    BvhImportOptions import;
    import.meters_per_unit = options.bvh_meters_per_unit;
    import.world_up = "z";
    subject.model = ModelFromBvh(bvh, import);
  } else {
    subject.model = ReadModelFile(model_path);
  }
  if (!options.markers.empty())
    ReadMarkerSetFile(ResolveModelsPath(options.markers), &subject.model);
  if (subject.model.num_markers() == 0) {
    throw InputError(model_path, "", "the subject has no markers",
                     "give a marker set with --markers (e.g. models/cmu_bvh.markers40.yaml)");
  }
  if (from_bvh || !options.motion_bvh.empty()) {
    // The clip at the studio rate, cut to the duration; retargeted when the
    // subject is a YAML model.
    const BvhFile clip = from_bvh ? bvh : ReadBvhFile(ResolveModelsPath(options.motion_bvh));
    Model clip_model = subject.model;
    if (!from_bvh) {
      BvhImportOptions import;
      import.meters_per_unit = options.bvh_meters_per_unit;
      import.world_up = "z";
      clip_model = ModelFromBvh(clip, import);
    }
    Eigen::MatrixXd motion = PoseFromBvhMotion(clip, clip_model, options.bvh_meters_per_unit);
    motion = ResampleMotion(clip_model, motion, 1.0 / clip.frame_time_s, rate_hz);
    if (options.duration_s > 0) {
      const int keep = std::max(1, static_cast<int>(std::lround(options.duration_s * rate_hz)));
      if (keep < motion.rows()) motion.conservativeResize(keep, Eigen::NoChange);
    }
    if (!from_bvh) {
      RetargetSummary retarget;
      motion = RetargetMotion(clip_model, motion, subject.model,
                              ReadRetargetFile(ResolveModelsPath(options.retarget)), &retarget);
      MC_LOG(kInfo) << "retargeted " << options.motion_bvh << " onto " << subject.model.name << ": "
                    << retarget.mapped_links << " links, root scale " << retarget.scale << ", "
                    << retarget.clamped << " coordinate-frames clamped to limits";
    }
    subject.placement =
        PlaceInVolume(subject.model, volume_min, volume_max, options.studio.marker_diameter_m / 2,
                      options.placement, &motion);
    subject.placed = true;
    subject.motion = std::move(motion);
  } else {
    ProceduralMotionOptions motion;
    motion.kind = options.motion;
    motion.duration_s = options.duration_s;
    motion.frame_rate_hz = rate_hz;
    motion.centre = Eigen::Vector3d(0.5 * (volume_min.x() + volume_max.x()),
                                    0.5 * (volume_min.y() + volume_max.y()), volume_min.z());
    motion.path_radius_m = std::min(
        0.6, 0.2 * std::min(volume_max.x() - volume_min.x(), volume_max.y() - volume_min.y()));
    motion.seed = options.studio.seed;
    subject.motion = ProceduralMotion(subject.model, motion);
    subject.placement = CheckInVolume(subject.model, subject.motion, volume_min, volume_max);
    subject.placed = true;
  }
  return subject;
}

std::vector<std::string> MarkerNames(const Model& model) {
  std::vector<std::string> names;
  for (const Marker& m : model.markers()) names.push_back(m.name);
  return names;
}

std::vector<std::string> CoordinateNames(const Model& model) {
  std::vector<std::string> names;
  for (const Dof& d : model.dofs()) names.push_back(d.name);
  return names;
}

// The files the trial was made from (the subject's, the motion's, the rig's).
Provenance MakeProvenance(const SynthOptions& options) {
  const bool subject_is_model = options.wand.empty() && options.static_markers.empty();
  auto model_input = [&](const std::string& name) {
    return subject_is_model && !name.empty() ? ResolveModelsPath(name) : std::string();
  };
  return StageProvenance("mc-synth", options.command_line,
                         {model_input(options.model), model_input(options.markers), options.wand,
                          options.static_markers, model_input(options.motion_bvh),
                          model_input(options.retarget), ResolveModelsPath(options.rig)},
                         {});
}

// Renders every camera-frame (in parallel, a batch of frames at a time) and
// streams them to a frames file: the true projections of the visible markers
// plus the ghosts (dimmer reflections), on a dark sensor with noise. Each
// worker encodes the images it rendered; the writer only stores the chunks.
void WriteSynthFrames(const SynthOptions& options, const Calibration& calibration,
                      const TrialInfo& trial, const std::vector<FrameObservation>& observations,
                      const TruthData& truth, const Provenance& provenance) {
  const int C = static_cast<int>(calibration.cameras.size());
  const int T = static_cast<int>(observations.size());
  std::vector<FrameCameraInfo> cameras;
  for (const Camera& camera : calibration.cameras) {
    cameras.push_back({camera.id, camera.width, camera.height, options.render.bit_depth});
  }
  FramesWriterOptions writer_options;
  writer_options.num_threads = options.threads;
  writer_options.sync_on_flush = false;
  writer_options.compression = options.frames_compression;
  writer_options.deflate_level = options.deflate_level;
  TrialInfo frames_trial = trial;
  frames_trial.frame_index.clear();
  FramesWriter writer =
      FramesWriter::Create(options.frames_path, cameras, frames_trial, provenance, writer_options);

  const int workers = std::max(1, options.threads);
  const int batch = std::max(1, std::min(4 * workers, T));  // frames rendered at a time
  std::vector<std::vector<Renderer>> renderers(workers);
  for (auto& per_camera : renderers) {
    for (const Camera& camera : calibration.cameras) {
      per_camera.emplace_back(camera.width, camera.height, options.render);
    }
  }
  std::vector<std::vector<uint8_t>> images(static_cast<size_t>(batch) * C);
  for (int i = 0; i < batch * C; ++i) images[i].resize(cameras[i % C].image_bytes());
  // The encoded images of the batch: the bytes (in `encoded`, or the image
  // itself when encoding would not shrink it) and their filter masks.
  std::vector<std::vector<uint8_t>> encoded(images.size());
  std::vector<std::span<const uint8_t>> chunks(images.size());
  std::vector<uint32_t> masks(images.size(), 0);
  size_t max_image_bytes = 0;
  for (const FrameCameraInfo& camera : cameras) {
    max_image_bytes = std::max(max_image_bytes, camera.image_bytes());
  }
  std::vector<h5::Lz4ChunkEncoder> lz4;
  if (options.frames_compression == FrameCompression::kLz4) {
    lz4.assign(workers, h5::Lz4ChunkEncoder(max_image_bytes));
  }
  std::vector<std::vector<RenderBlob>> blobs(workers);
  std::vector<CameraFrame> frame(C);

  Progress progress("rendering", T);
  for (int first = 0; first < T; first += batch) {
    const int count = std::min(batch, T - first);
    ParallelFor(0, static_cast<int64_t>(count) * C, workers, [&](int64_t item, int worker) {
      const int f = first + static_cast<int>(item / C), c = static_cast<int>(item % C);
      const FrameObservation& obs = observations[f];
      if (obs.camera_missing[c]) return;
      auto& list = blobs[worker];
      list.clear();
      for (const Projection& p : obs.projections[c]) {
        if (p.visible) list.push_back({p.pixel, p.radius_px, 1.0});
      }
      for (const SimulatedBlob& b : obs.blobs[c]) {
        if (b.marker == -1) list.push_back({b.pixel, b.radius_px, 0.6});
      }
      const uint64_t seed = options.studio.seed * 1000003ULL + static_cast<uint64_t>(f) * C + c;
      std::vector<uint8_t>& image = images[item];
      renderers[worker][c].Render(list, seed, image.data());
      if (options.frames_compression == FrameCompression::kLz4) {
        const std::span<const uint8_t> chunk =
            lz4[worker].Encode(image.data(), image.size(), &masks[item]);
        if (masks[item] == 0) {
          encoded[item].assign(chunk.begin(), chunk.end());
          chunks[item] = encoded[item];
        } else {
          chunks[item] = image;
        }
      } else if (options.frames_compression == FrameCompression::kDeflate) {
        masks[item] =
            h5::DeflateChunk(image.data(), image.size(), options.deflate_level, &encoded[item]);
        chunks[item] = encoded[item];
      }
    });
    for (int k = 0; k < count; ++k) {
      const int f = first + k;
      for (int c = 0; c < C; ++c) {
        const bool missing = observations[f].camera_missing[c];
        const size_t item = static_cast<size_t>(k) * C + c;
        frame[c].pixels = missing ? nullptr : images[item].data();
        frame[c].chunk = missing ? std::span<const uint8_t>() : chunks[item];
        frame[c].chunk_filter_mask = masks[item];
        frame[c].status = missing ? FrameStatus::kMissing : FrameStatus::kOk;
        frame[c].device_timestamp_ns =
            static_cast<int64_t>(std::llround(f * 1e9 / trial.frame_rate_hz));
        frame[c].host_timestamp_ns = frame[c].device_timestamp_ns;
      }
      writer.WriteFrame(trial.frame_index[f], frame);
      progress.Advance();
    }
  }
  writer.Close(&truth);
}

}  // namespace

std::string ResolveModelsPath(const std::string& name_or_path) {
  std::error_code ec;
  if (std::filesystem::exists(name_or_path, ec)) return name_or_path;
  const std::filesystem::path in_models = std::filesystem::path(MC_MODELS_DIR) / name_or_path;
  for (const std::string& candidate : {in_models.string(), in_models.string() + ".yaml"}) {
    if (std::filesystem::exists(candidate, ec)) return candidate;
  }
  return name_or_path;  // the reader reports the missing file
}

void SynthOptions::Validate() const {
  if (model.empty())
    throw OptionsError("--model must name a model YAML, a BVH file or a model name");
  if (rig.empty()) throw OptionsError("--rig must name a calibration YAML or a rig name");
  if (!(duration_s >= 0)) throw OptionsError("--duration-s must be >= 0 s");
  if (!(frame_rate_hz >= 0))
    throw OptionsError("--rate-hz must be > 0 Hz (or 0 for the rig's rate)");
  if (!(bvh_meters_per_unit > 0)) throw OptionsError("--bvh-unit-m must be > 0 m");
  if (motion_bvh.empty() != retarget.empty()) {
    throw OptionsError(
        "--motion-bvh and --retarget go together (the clip and the map onto --model)");
  }
  if (render.bit_depth != 8 && render.bit_depth != 16)
    throw OptionsError("--bit-depth must be 8 or 16");
  if (deflate_level < 1 || deflate_level > 9)
    throw OptionsError("--deflate-level must be 1 to 9, not " + std::to_string(deflate_level));
  if (frames_path.empty() && centroids_path.empty() && points_path.empty() && labels_path.empty() &&
      pose_path.empty()) {
    throw OptionsError(
        "no output: give at least one of --frames, --centroids-out, --points, --labels-out, "
        "--pose-out");
  }
  studio.Validate();  // OptionsError: a usage error
}

std::string SynthSummary::Report() const {
  std::ostringstream out;
  out << "mc-synth: " << num_frames << " frames, " << num_cameras << " cameras, " << num_markers
      << " markers, " << num_dof << " DOF in " << seconds << " s\n";
  if (projections_total > 0) {
    out << "  marker views visible: " << projections_visible << " of " << projections_total << " ("
        << 100.0 * projections_visible / projections_total << " %)\n";
  }
  out << "  blobs: " << blobs << " (" << ghost_blobs << " ghosts, " << merged_blobs << " merged)"
      << ", missing camera-frames: " << missing_camera_frames << "\n";
  out << "  points: " << points << " (" << ghost_points
      << " ghosts), labeled marker-frames: " << labeled_marker_frames;
  if (placement_checked) out << "\n  " << placement.Report();
  return out.str();
}

SynthSummary RunSynth(const SynthOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  SynthSummary summary;

  const std::string rig_path = ResolveModelsPath(options.rig);
  const Calibration calibration = ReadCalibrationFile(rig_path);
  if (calibration.cameras.empty()) {
    throw InputError(rig_path, "", "the rig has no cameras", "add cameras to the calibration file");
  }
  const double rate_hz = options.frame_rate_hz > 0       ? options.frame_rate_hz
                         : calibration.frame_rate_hz > 0 ? calibration.frame_rate_hz
                                                         : 30.0;
  Eigen::Vector3d volume_min(-1.5, -1.5, 0), volume_max(1.5, 1.5, 2.0);
  if (calibration.has_capture_volume) {
    volume_min = calibration.volume_min;
    volume_max = calibration.volume_max;
  }
  Subject subject = LoadSubject(options, rate_hz, volume_min, volume_max);
  if (subject.placed) {
    summary.placement = subject.placement;
    summary.placement_checked = true;
    if (subject.placement.Fits()) {
      MC_LOG(kDebug) << "mc-synth: " << subject.placement.Report();
    } else {
      MC_LOG(kWarning) << "mc-synth: the subject leaves the capture volume ("
                       << volume_min.transpose() << ") to (" << volume_max.transpose()
                       << ") m: " << subject.placement.Report()
                       << "; mc-triangulate drops points outside it by default (try --placement "
                          "centre, a rig with a larger capture_volume, or a shorter --duration-s)";
    }
  }
  const Model& model = subject.model;
  const Model truth_model = PerturbMarkers(model, options.studio.skin_slide_m, options.studio.seed);
  const Studio studio(truth_model, calibration.cameras, options.studio, volume_min, volume_max);

  const int T = static_cast<int>(subject.motion.rows());
  const int C = static_cast<int>(calibration.cameras.size());
  const int M = model.num_markers();
  const int D = model.num_dof();
  summary.num_frames = T;
  summary.num_cameras = C;
  summary.num_markers = M;
  summary.num_dof = D;

  std::vector<FrameObservation> observations(T);
  {
    Progress progress("observing", T);
    ParallelFor(0, T, options.threads, [&](int64_t f, int) {
      observations[f] = studio.Observe(static_cast<int>(f), subject.motion.row(f).transpose());
      progress.Advance();
    });
  }

  TrialInfo trial;
  trial.frame_rate_hz = rate_hz;
  trial.frame_index.resize(T);
  for (int f = 0; f < T; ++f) trial.frame_index[f] = f;
  trial.calibration_yaml = CalibrationToYaml(calibration);
  trial.model_yaml = ModelToYaml(model);

  // The truth every output carries in /truth.
  TruthData truth;
  truth.marker_names = MarkerNames(model);
  truth.num_frames = T;
  truth.marker_position.resize(static_cast<size_t>(T) * M * 3);
  truth.coordinate_names = CoordinateNames(model);
  truth.q.resize(static_cast<size_t>(T) * D);
  for (const Camera& camera : calibration.cameras) truth.camera_ids.push_back(camera.id);
  truth.projection_offsets.push_back(0);
  for (int f = 0; f < T; ++f) {
    const FrameObservation& obs = observations[f];
    for (int m = 0; m < M; ++m) {
      for (int k = 0; k < 3; ++k)
        truth.marker_position[(static_cast<size_t>(f) * M + m) * 3 + k] = obs.marker_in_world[m][k];
    }
    for (int d = 0; d < D; ++d) truth.q[static_cast<size_t>(f) * D + d] = subject.motion(f, d);
    for (int c = 0; c < C; ++c) {
      for (const Projection& p : obs.projections[c]) {
        truth.projection_marker.push_back(p.marker);
        truth.projection_x.push_back(static_cast<float>(p.pixel.x()));
        truth.projection_y.push_back(static_cast<float>(p.pixel.y()));
        truth.projection_visible.push_back(p.visible ? 1 : 0);
        ++summary.projections_total;
        summary.projections_visible += p.visible ? 1 : 0;
      }
      truth.projection_offsets.push_back(static_cast<int64_t>(truth.projection_marker.size()));
      summary.missing_camera_frames += obs.camera_missing[c];
    }
  }

  // Centroids: the blobs a detector would report.
  CentroidsData centroids;
  centroids.trial = trial;
  for (const Camera& camera : calibration.cameras) {
    centroids.camera_ids.push_back(camera.id);
    centroids.image_sizes.push_back({camera.width, camera.height});
  }
  centroids.offsets.push_back(0);
  for (int f = 0; f < T; ++f) {
    for (int c = 0; c < C; ++c) {
      centroids.status.push_back(static_cast<uint8_t>(
          observations[f].camera_missing[c] ? FrameStatus::kMissing : FrameStatus::kOk));
      for (const SimulatedBlob& blob : observations[f].blobs[c]) {
        Centroid centroid;
        centroid.x = static_cast<float>(blob.pixel.x());
        centroid.y = static_cast<float>(blob.pixel.y());
        centroid.radius = static_cast<float>(blob.radius_px);
        centroid.area = static_cast<float>(M_PI * blob.radius_px * blob.radius_px);
        const double sigma =
            std::max(options.render.min_sigma_px, options.render.sigma_per_radius * blob.radius_px);
        centroid.sum_intensity =
            static_cast<float>(options.render.peak_dn * 2 * M_PI * sigma * sigma);
        centroid.peak = static_cast<float>(std::min(255.0, options.render.peak_dn));
        centroid.roundness = 1.0f;
        centroid.flags = options.render.peak_dn >= 255 ? kCentroidSaturated : 0;
        centroids.centroids.push_back(centroid);
        truth.centroid_marker.push_back(blob.marker);
        summary.ghost_blobs += blob.marker == -1;
        summary.merged_blobs += blob.marker == -2;
      }
      centroids.offsets.push_back(static_cast<int64_t>(centroids.centroids.size()));
    }
  }
  summary.blobs = static_cast<int64_t>(centroids.centroids.size());

  // Points: oracle triangulations plus ghosts, in shuffled order.
  PointsData points;
  points.trial = trial;
  points.camera_ids = centroids.camera_ids;
  points.offsets.push_back(0);
  points.ray_offsets.push_back(0);
  for (int f = 0; f < T; ++f) {
    for (const SimulatedPoint& p : observations[f].points) {
      points.position.push_back(p.position);
      points.residual_px.push_back(static_cast<float>(p.residual_px));
      points.ray_distance_m.push_back(static_cast<float>(p.ray_distance_m));
      for (const auto& [c, b] : p.camera_blob) {
        points.ray_camera.push_back(c);
        points.ray_centroid.push_back(b);
      }
      points.ray_offsets.push_back(static_cast<int64_t>(points.ray_camera.size()));
      truth.point_marker.push_back(p.marker);
      summary.ghost_points += p.marker < 0;
    }
    points.offsets.push_back(static_cast<int64_t>(points.position.size()));
  }
  summary.points = static_cast<int64_t>(points.position.size());

  // Labels: every reconstructed marker at its true position (plus label noise),
  // ghost points left unlabeled.
  LabelsData labels;
  labels.trial = trial;
  labels.marker_names = truth.marker_names;
  labels.num_frames = T;
  labels.position.assign(static_cast<size_t>(T) * M * 3, kNaN);
  labels.confidence.assign(static_cast<size_t>(T) * M, 0.0f);
  labels.flags.assign(static_cast<size_t>(T) * M, 0);
  labels.point_index.assign(static_cast<size_t>(T) * M, -1);
  labels.unlabeled_offsets.push_back(0);
  labels.tracking_pose = truth.q;
  labels.tracking_dof = D;
  std::mt19937_64 label_rng(options.studio.seed ^ 0x1abe15ULL);
  std::normal_distribution<double> label_noise(0.0, options.studio.label_noise_m);
  for (int f = 0; f < T; ++f) {
    const auto& frame_points = observations[f].points;
    for (int i = 0; i < static_cast<int>(frame_points.size()); ++i) {
      const SimulatedPoint& p = frame_points[i];
      if (p.marker < 0) {
        labels.unlabeled_position.push_back(p.position);
        continue;
      }
      const size_t cell = static_cast<size_t>(f) * M + p.marker;
      for (int k = 0; k < 3; ++k) {
        const double n = options.studio.label_noise_m > 0 ? label_noise(label_rng) : 0.0;
        labels.position[cell * 3 + k] = observations[f].marker_in_world[p.marker][k] + n;
      }
      labels.confidence[cell] = 1.0f;
      labels.flags[cell] = kLabelMeasured;
      labels.point_index[cell] = i;
      ++summary.labeled_marker_frames;
    }
    labels.unlabeled_offsets.push_back(static_cast<int64_t>(labels.unlabeled_position.size()));
  }

  // Pose: the truth itself.
  PoseData pose;
  pose.trial = trial;
  pose.coordinate_names = truth.coordinate_names;
  pose.num_frames = T;
  pose.q = truth.q;
  pose.marker_names = truth.marker_names;
  pose.residual_rms_m.assign(T, 0.0f);
  pose.residual_max_m.assign(T, 0.0f);
  pose.marker_residual_m.assign(static_cast<size_t>(T) * M, 0.0f);
  pose.status.assign(T, kPoseConverged);

  // Each file's truth: the shared part, plus the blob-to-marker map where the
  // file holds those blobs (centroids) or points.
  Provenance provenance = MakeProvenance(options);
  if (summary.placement_checked) {
    provenance.notes.push_back("placement: " + summary.placement.Report());
    if (!summary.placement.Fits()) {
      provenance.notes.push_back("warning: the subject leaves the capture volume");
    }
  }
  TruthData shared_truth = truth;
  shared_truth.centroid_marker.clear();
  shared_truth.point_marker.clear();
  if (!options.centroids_path.empty()) {
    TruthData file_truth = shared_truth;
    file_truth.centroid_marker = truth.centroid_marker;
    WriteCentroidsFile(options.centroids_path, centroids, provenance, &file_truth);
  }
  if (!options.points_path.empty()) {
    TruthData file_truth = shared_truth;
    file_truth.point_marker = truth.point_marker;
    WritePointsFile(options.points_path, points, provenance, &file_truth);
  }
  if (!options.labels_path.empty()) {
    WriteLabelsFile(options.labels_path, labels, provenance, &shared_truth);
  }
  if (!options.pose_path.empty()) WritePoseFile(options.pose_path, pose, provenance, &shared_truth);
  if (!options.frames_path.empty()) {
    WriteSynthFrames(options, calibration, trial, observations, shared_truth, provenance);
  }

  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace mc
