#include "tools/mc-calibrate/wand_calibration.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/util/error.h"
#include "core/util/log.h"
#include "formats/calibration/floor_file.h"
#include "formats/calibration/wand_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

std::vector<Camera> InitialCameras(const CentroidsData& centroids, const std::string& path) {
  std::vector<Camera> cameras(centroids.num_cameras());
  Calibration initial;
  if (!path.empty()) initial = ReadCalibrationFile(path);
  for (int c = 0; c < centroids.num_cameras(); ++c) {
    Camera& camera = cameras[c];
    camera.id = centroids.camera_ids[c];
    camera.width = centroids.image_sizes[c][0];
    camera.height = centroids.image_sizes[c][1];
    if (path.empty()) {
      camera.intrinsics.fx = camera.intrinsics.fy = camera.width;
      camera.intrinsics.cx = 0.5 * (camera.width - 1);
      camera.intrinsics.cy = 0.5 * (camera.height - 1);
      continue;
    }
    const int index = initial.FindCamera(camera.id);
    if (index < 0) {
      throw InputError(path, "", "has no camera '" + camera.id + "' (the wand trial has it)",
                       "add the camera's intrinsics, or leave out --intrinsics");
    }
    const Camera& given = initial.cameras[index];
    if (given.width != camera.width || given.height != camera.height) {
      throw InputError(path, "camera '" + camera.id + "'",
                       "image size " + std::to_string(given.width) + "x" +
                           std::to_string(given.height) + " differs from the wand trial's " +
                           std::to_string(camera.width) + "x" + std::to_string(camera.height),
                       "give the intrinsics of the cameras that recorded the trial");
    }
    camera.serial = given.serial;
    camera.intrinsics = given.intrinsics;
  }
  return cameras;
}

void CheckSightings(const std::string& trial, const Wand& wand, const std::vector<Camera>& cameras,
                    const WandDetectionSummary& detection, int min_sightings) {
  int64_t total = 0;
  for (int64_t n : detection.sightings_per_camera) total += n;
  if (total == 0) {
    throw InputError(trial, "",
                     wand.marker_count == 2
                         ? "the two-marker wand was never found: no camera-frame holds exactly "
                           "two blobs"
                         : "the wand was never found: no camera-frame holds three collinear "
                           "blobs in the wand's distance ratio",
                     "check that the wand file matches the wand that was waved (marker "
                     "positions), and that the trial is a wand wave");
  }
  std::string few;
  for (size_t c = 0; c < cameras.size(); ++c) {
    const int64_t n = detection.sightings_per_camera[c];
    if (n < min_sightings) {
      few += (few.empty() ? "" : ", ") + cameras[c].id + " (" + std::to_string(n) + ")";
    }
  }
  if (!few.empty()) {
    throw InputError(trial, "",
                     "too few wand sightings in camera(s) " + few + "; each needs at least " +
                         std::to_string(min_sightings),
                     "wave the wand longer where these cameras see it (or lower --min-sightings)");
  }
}

// Bundle input: one wand pose per frame that at least two cameras saw.
WandBundle MakeBundle(const Wand& wand, const std::vector<WandSighting>& sightings,
                      std::vector<Camera> cameras, int fixed_camera) {
  WandBundle bundle;
  bundle.cameras = std::move(cameras);
  bundle.fixed_camera = fixed_camera;
  const std::vector<uint8_t> placed(bundle.cameras.size(), 1);
  size_t i = 0;
  while (i < sightings.size()) {
    size_t j = i;
    while (j < sightings.size() && sightings[j].frame == sightings[i].frame) ++j;
    std::array<Eigen::Vector3d, 3> markers;
    const int count = wand.marker_count;
    if (j - i >= 2 && TriangulateWandFrame(bundle.cameras, placed, &sightings[i],
                                           sightings.data() + j, count, &markers)) {
      Eigen::Vector3d axis = markers[wand.last_marker()] - markers[0];
      if (axis.norm() > 0) {
        axis.normalize();
        // The least-squares first marker given the axis.
        Eigen::Vector3d first = Eigen::Vector3d::Zero();
        for (int k = 0; k < count; ++k) first += markers[k] - wand.marker_position_m[k] * axis;
        first /= count;
        const int index = static_cast<int>(bundle.wand_poses.size());
        Eigen::Matrix<double, 6, 1> pose;
        pose << first, axis;
        bundle.wand_poses.push_back(pose);
        bundle.wand_frames.push_back(sightings[i].frame);
        for (size_t s = i; s < j; ++s) {
          for (int k = 0; k < count; ++k) {
            WandObservation o;
            o.wand = index;
            o.camera = sightings[s].camera;
            o.marker = k;
            o.pixel = sightings[s].pixel[k];
            bundle.observations.push_back(o);
          }
        }
      }
    }
    i = j;
  }
  return bundle;
}

// Moves the whole bundle by new_from_old (reprojections do not change).
void TransformBundle(const Rigid3d& new_from_old, WandBundle* bundle) {
  for (Camera& camera : bundle->cameras) {
    camera.world_from_camera = new_from_old * camera.world_from_camera;
  }
  for (auto& pose : bundle->wand_poses) {
    pose.head<3>() = new_from_old * Eigen::Vector3d(pose.head<3>());
    pose.tail<3>() = new_from_old.rotation * Eigen::Vector3d(pose.tail<3>());
  }
}

// The conventional world frame of a calibration without a floor trial:
// origin at the wave's centre, z along the cameras' mean image-up direction,
// x along the horizontal part of the first camera's x axis.
Rigid3d ConventionalWorldFromCurrent(const WandBundle& bundle, const Wand& wand) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& pose : bundle.wand_poses) {
    centre += pose.head<3>() + 0.5 * wand.length_m() * pose.tail<3>();
  }
  if (!bundle.wand_poses.empty()) centre /= static_cast<double>(bundle.wand_poses.size());
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  for (const Camera& camera : bundle.cameras)
    up -= camera.world_from_camera.RotationMatrix().col(1);
  if (up.norm() < 1e-9) up = -bundle.cameras[0].world_from_camera.RotationMatrix().col(1);
  up.normalize();
  Eigen::Vector3d x = bundle.cameras[0].world_from_camera.RotationMatrix().col(0);
  x -= x.dot(up) * up;
  if (x.norm() < 1e-9) x = up.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d current_from_new;
  current_from_new.col(0) = x;
  current_from_new.col(1) = up.cross(x);
  current_from_new.col(2) = up;
  const Rigid3d current_from_new_frame(current_from_new, centre);
  return current_from_new_frame.Inverse();
}

}  // namespace

void CalibrateCamerasOptions::Validate() const {
  if (wand_trial_path.empty()) throw UsageError("give the wand trial (a centroids file)");
  if (wand_path.empty()) throw UsageError("--wand must name the wand YAML");
  if (output_path.empty()) throw UsageError("-o must name the calibration YAML to write");
  if (floor_trial_path.empty() != floor_frame_path.empty())
    throw UsageError("--floor and --floor-frame go together: the trial and its markers' YAML");
  if (min_sightings < 10) throw UsageError("--min-sightings must be >= 10");
  if (!refine_path.empty() && !intrinsics_path.empty())
    throw UsageError(
        "--refine and --intrinsics exclude each other: --refine starts from the "
        "previous calibration's intrinsics");
  if (!refine_path.empty() && !floor_trial_path.empty())
    throw UsageError("--refine keeps the previous calibration's world frame: leave out --floor");
  moves.Validate();
  detection.Validate();
  adjustment.Validate();
}

CalibrateCamerasSummary RunCalibrateCameras(const CalibrateCamerasOptions& options) {
  options.Validate();
  CalibrateCamerasSummary summary;
  const Wand wand = ReadWandFile(options.wand_path);
  const CentroidsData centroids = ReadCentroidsFile(options.wand_trial_path);
  FloorFrame floor;
  CentroidsData floor_trial;
  if (!options.floor_trial_path.empty()) {  // read first: a bad file fails fast
    floor = ReadFloorFile(options.floor_frame_path);
    floor_trial = ReadCentroidsFile(options.floor_trial_path);
  }
  Calibration previous;
  std::vector<Camera> previous_cameras;
  if (!options.refine_path.empty()) {
    previous = ReadCalibrationFile(options.refine_path);
    previous_cameras =
        PreviousCameras(previous, options.refine_path, centroids.camera_ids, centroids.image_sizes);
  }
  std::vector<Camera> cameras = options.refine_path.empty()
                                    ? InitialCameras(centroids, options.intrinsics_path)
                                    : previous_cameras;
  if (options.intrinsics_path.empty() && options.refine_path.empty()) {
    MC_LOG(kWarning) << "no --intrinsics: starting from fx = fy = image width, no distortion";
  }

  std::vector<WandSighting> sightings =
      DetectWand(centroids, wand, options.detection, &summary.detection);
  CheckSightings(options.wand_trial_path, wand, cameras, summary.detection, options.min_sightings);
  MC_LOG(kInfo) << "wand found in " << sightings.size() << " camera-frames, "
                << summary.detection.frames_with_two_cameras
                << " frames seen by two or more cameras";

  if (options.refine_path.empty()) {
    EstimateInitialPoses(wand, sightings, options.initial, options.wand_trial_path, &cameras,
                         &summary.initial);
  } else {
    // The gauge: the camera with the most sightings (the result is moved into
    // the previous world frame afterwards anyway).
    const auto& counts = summary.detection.sightings_per_camera;
    summary.initial.reference_camera =
        static_cast<int>(std::max_element(counts.begin(), counts.end()) - counts.begin());
  }
  std::vector<int64_t> ambiguous_ends(cameras.size(), 0);
  if (wand.marker_count == 2) {
    std::vector<int> order = summary.initial.order;
    if (order.empty()) {  // --refine: the best-seeing cameras first
      for (size_t c = 0; c < cameras.size(); ++c) order.push_back(static_cast<int>(c));
      const auto& counts = summary.detection.sightings_per_camera;
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return counts[a] > counts[b]; });
    }
    ambiguous_ends = OrderTwoMarkerEnds(cameras, order, options.end_ordering, &sightings);
    MC_LOG(kInfo) << "two-marker wand: ends matched between cameras in " << sightings.size()
                  << " camera-frames";
  }
  WandBundle bundle =
      MakeBundle(wand, sightings, std::move(cameras), summary.initial.reference_camera);
  WandBundleAdjustmentOptions adjustment = options.adjustment;
  WandBundleAdjustmentSummary adjustment_summary;
  AdjustWandBundle(wand, adjustment, &bundle, &adjustment_summary);
  CameraMoves moves;
  if (!options.refine_path.empty()) {
    TransformBundle(AlignToPreviousCameras(bundle.cameras, previous_cameras, options.moves, &moves),
                    &bundle);
  } else if (options.floor_trial_path.empty()) {
    TransformBundle(ConventionalWorldFromCurrent(bundle, wand), &bundle);
  } else {
    TransformBundle(AlignToFloor(floor_trial, options.floor_trial_path, bundle.cameras, floor,
                                 options.floor, &summary.floor),
                    &bundle);
  }

  summary.report = BuildCalibrationReport(bundle, wand, summary.detection.sightings_per_camera,
                                          adjustment_summary, options.report);
  if (!options.floor_trial_path.empty()) {
    summary.report.has_floor = true;
    summary.report.floor_markers = summary.floor.markers_matched;
    summary.report.floor_fit_rms_mm = summary.floor.fit_rms_mm;
  }
  if (!options.refine_path.empty()) summary.report.AddMoves(moves);
  summary.report.two_marker_wand = wand.marker_count == 2;
  for (size_t c = 0; c < summary.report.cameras.size(); ++c) {
    summary.report.cameras[c].crowded = summary.detection.crowded_per_camera[c];
    summary.report.cameras[c].ambiguous_ends = ambiguous_ends[c];
  }
  Calibration& calibration = summary.calibration;
  if (!options.refine_path.empty()) calibration = previous;  // its up axis and volume
  calibration.up_axis = options.refine_path.empty() ? "z" : previous.up_axis;
  calibration.frame_rate_hz = centroids.trial.frame_rate_hz;
  calibration.cameras = bundle.cameras;
  if (!calibration.has_capture_volume) {
    // Where the cameras see together, not only where the wand went.
    std::vector<Eigen::Vector3d> wand_markers;
    for (const auto& pose : bundle.wand_poses) {
      wand_markers.push_back(pose.head<3>());
      wand_markers.push_back(pose.head<3>() + wand.length_m() * pose.tail<3>());
    }
    CaptureVolumeOptions volume_options = options.volume;
    volume_options.floor_known = !options.floor_trial_path.empty();
    summary.volume = CaptureVolumeFromCameras(bundle.cameras, wand_markers, volume_options);
    calibration.has_capture_volume = summary.volume.found;
    calibration.volume_min = summary.volume.min;
    calibration.volume_max = summary.volume.max;
    if (summary.volume.found) {
      MC_LOG(kInfo) << "mc-calibrate cameras: " << summary.volume.Describe() << " (seen by "
                    << volume_options.min_views << "+ cameras)";
    } else {
      MC_LOG(kWarning) << "mc-calibrate cameras: " << summary.volume.Describe()
                       << "; mc-triangulate then searches without bounds (slower)";
    }
  }
  WriteCalibrationFile(options.output_path, calibration);
  if (!options.report_path.empty()) {
    yaml::WriteTextFileAtomically(options.report_path, summary.report.Json());
  }
  return summary;
}

}  // namespace mc
