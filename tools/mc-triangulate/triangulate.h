#pragma once

// mc-triangulate: a centroids file (2D blobs per camera-frame) and a camera
// calibration in, a points file (unlabeled 3D points with the rays that made
// each) out. The method is in tools/mc-triangulate/README.md; the per-frame
// core in frame_triangulator.h.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "formats/calibration/calibration_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/points_file.h"
#include "tools/mc-triangulate/frame_triangulator.h"

namespace mc {

enum class VolumeMode {
  kCalibration,  // the calibration's capture_volume when it has one, else none
  kNone,         // no volume: points anywhere in front of the cameras
  kGiven,        // volume_min, volume_max of the options
};

struct TriangulateOptions {
  std::string input_path;        // centroids file (*.c2d.h5)
  std::string output_path;       // points file (*.m3d.h5)
  std::string calibration_path;  // optional: wins over the input's embedded calibration

  int min_cameras = 2;            // rays of different cameras a point needs (>= 2)
  double max_residual_px = 0.75;  // largest reprojection error of any ray of a point (px)
  double max_residual_mm = 0;     // largest distance of any ray to its point; 0: ray_tolerance_mm
  double ray_tolerance_mm = 5.0;  // a ray joins a (virtual) marker passing this close (mm)
  // Rays whose reprojection error exceeds this many times their camera's
  // noise are dropped from their point (the noise is estimated per camera
  // from the trial itself, EstimateCameraNoise); 0: max_residual_px only.
  double outlier_sigma = 4.0;
  VolumeMode volume_mode = VolumeMode::kCalibration;
  Eigen::Vector3d volume_min = Eigen::Vector3d::Zero();  // m, with kGiven
  Eigen::Vector3d volume_max = Eigen::Vector3d::Zero();
  PairSearch pair_search = PairSearch::kEpipolar;

  int threads = 1;
  std::string command_line;  // provenance

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
  // The per-frame limits in SI units, with the volume resolved against
  // `calibration`.
  TriangulationParams Params(const Calibration& calibration) const;
};

struct TriangulateSummary {
  int64_t frames = 0;
  int cameras = 0;
  int64_t centroids = 0;
  int64_t rays = 0;                   // centroids that became rays
  int64_t missing_camera_frames = 0;  // status missing: contributed nothing
  int64_t points = 0;
  int64_t rays_used = 0;                // rays in points
  std::vector<int64_t> points_by_rays;  // [k]: points with k rays
  int64_t pair_tests = 0;
  int64_t candidates = 0;
  int64_t ghosts_dropped = 0;
  bool has_volume = false;
  // Points dropped because they lay outside the volume (FrameCounts::
  // outside_volume), the frames that lost any, the most one frame lost, and
  // the box around all of them (m, world).
  int64_t outside_volume = 0;
  int64_t frames_with_outside = 0;
  int64_t most_outside_in_frame = 0;
  int64_t most_outside_frame = -1;  // row of the frame that lost the most
  Eigen::Vector3d outside_min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d outside_max = -outside_min;
  std::vector<double> camera_noise_px;  // per camera: estimated noise (NaN: too few rays)
  std::vector<double> camera_limit_px;  // per camera: the reprojection limit used
  std::string calibration_source;       // the --calibration path, or "<input>: /calibration"
  double seconds = 0;                   // triangulation only (not the file I/O)
  double noise_seconds = 0;             // the noise estimate's pass

  void Add(const FramePoints& frame);
  std::string Report() const;  // a few human lines for stderr
  // The share of the points (kept and dropped) that lay outside the volume.
  double OutsideShare() const;
  // A warning when the volume dropped more than kOutsideWarnShare of the
  // points, or kOutsideWarnPerFrame points of one frame (a limb's markers):
  // how many, where, what to do. Empty otherwise.
  std::string VolumeWarning() const;
};

inline constexpr double kOutsideWarnShare = 0.005;
inline constexpr int kOutsideWarnPerFrame = 3;

// The calibration's cameras in the order of the centroids' cameras. Throws
// InputError naming the file and dataset for a camera the calibration lacks,
// an image size that differs, and a camera with the whole capture volume
// behind it (when `params` has a volume).
std::vector<Camera> MatchCameras(const CentroidsData& centroids, const std::string& centroids_name,
                                 const Calibration& calibration,
                                 const std::string& calibration_name,
                                 const TriangulationParams& params);

// The frames the noise estimate triangulates at most.
inline constexpr int64_t kNoiseMaxFrames = 300;

// The reprojection noise of each camera of `rig`: triangulates up to
// `max_frames` frames spread evenly over the trial, and per camera takes
// sqrt(median(e^2) / ln 4) of the reprojection errors e of the rays of points
// with at least 4 rays (for a 2D Gaussian of per-axis SD s, the median of
// e^2 is s^2 ln 4), each e^2 first divided by 1 - 3 / 2n for a point of n
// rays (the share of the error the fit leaves). NaN for a camera with fewer
// than 30 such rays.
std::vector<double> EstimateCameraNoise(const TriangulationRig& rig, const CentroidsData& centroids,
                                        int threads, int64_t max_frames = kNoiseMaxFrames);

// Triangulates every frame in memory (options.threads workers); the result
// has the centroids' trial and cameras (a caller that triangulated with
// another calibration replaces trial.calibration_yaml) and no provenance.
// Deterministic whatever the thread count.
PointsData TriangulateCentroids(const CentroidsData& centroids, const Calibration& calibration,
                                const TriangulateOptions& options, TriangulateSummary* summary);

// Reads the input and the calibration, triangulates, writes the output
// atomically with the provenance. Never reads /truth.
TriangulateSummary RunTriangulate(const TriangulateOptions& options);

}  // namespace mc
