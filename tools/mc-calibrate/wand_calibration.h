#pragma once

// `mc-calibrate cameras`: the whole studio from a wand wave. Finds the wand in
// every camera's blobs, estimates the cameras' poses (essential matrix of the
// best pair, PnP for the rest), runs the bundle adjustment, puts the world
// frame where a user expects it, writes the calibration YAML and a report.
//
// With a floor trial the world frame is the floor file's. Without one: origin at the centre of the
// wave's markers, z up along the cameras' mean image-up direction, x along the horizontal part of
// the first camera's x axis. Only the scale is measured (the wand); origin and orientation are a
// convention.

#include <string>

#include "formats/calibration/calibration_file.h"
#include "tools/mc-calibrate/calibration_report.h"
#include "tools/mc-calibrate/capture_volume.h"
#include "tools/mc-calibrate/floor_alignment.h"
#include "tools/mc-calibrate/initial_poses.h"
#include "tools/mc-calibrate/wand_bundle_adjustment.h"
#include "tools/mc-calibrate/wand_detection.h"
#include "tools/mc-calibrate/wand_refine.h"

namespace mc {

struct CalibrateCamerasOptions {
  std::string wand_trial_path;  // centroids file (mc-centroid output)
  std::string wand_path;        // wand YAML
  // Initial intrinsics per camera id (a calibration YAML; its poses are
  // ignored). Empty: fx = fy = image width, principal point at the centre, no
  // distortion.
  std::string intrinsics_path;
  std::string output_path;  // calibration YAML
  std::string report_path;  // JSON; empty: none
  // A static trial of the floor frame (centroids) and its YAML: they set the
  // origin, the axes and up. Both or neither.
  std::string floor_trial_path;
  std::string floor_frame_path;
  FloorAlignmentOptions floor;
  // --refine: an existing calibration of these cameras. The adjustment starts
  // from its poses and intrinsics (no essential matrix, --intrinsics not
  // used), the result keeps its world frame (no floor trial), and the report
  // says which cameras moved.
  std::string refine_path;
  CameraMoveOptions moves;
  int min_sightings = 50;  // per camera
  WandDetectionOptions detection;
  InitialPosesOptions initial;
  EndOrderingOptions end_ordering;  // two-marker wands
  WandBundleAdjustmentOptions adjustment;
  CalibrationReportOptions report;
  CaptureVolumeOptions volume;  // the capture_volume written (floor_known is set here)
  int threads = 1;

  // Throws UsageError naming the option and the rule it breaks.
  void Validate() const;
};

struct CalibrateCamerasSummary {
  WandDetectionSummary detection;
  InitialPosesSummary initial;
  FloorAlignmentSummary floor;  // when a floor trial was given
  CalibrationReport report;
  CaptureVolume volume;  // the capture_volume written (not with --refine of a calibration with one)
  Calibration calibration;
};

CalibrateCamerasSummary RunCalibrateCameras(const CalibrateCamerasOptions& options);

}  // namespace mc
