#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/geometry/camera.h"
#include "core/kinematics/model.h"

namespace mc {

// The realism knobs of the virtual studio; every random choice is seeded.
struct StudioOptions {
  double centroid_noise_px = 0.05;   // SD of the 2D centroid error, per axis
  double marker_diameter_m = 0.014;  // sets each blob's radius in the image
  bool body_occlusion = true;        // capsules of the links hide markers
  double dropout_rate = 0.0;         // chance a visible marker is lost in one camera-frame
  double ghost_rate = 0.0;           // ghost blobs per camera-frame, as a fraction of the markers
  double ghost_point_rate = 0.0;     // ghost 3D points per frame, as a fraction of the markers
  double merge_factor = 1.0;         // blobs merge when closer than merge_factor * (r1 + r2)
  double missing_camera_frame_rate = 0.0;  // chance a whole camera-frame is lost
  double skin_slide_m = 0.0;               // SD per axis of a per-trial offset of every marker
  double label_noise_m = 0.0;              // SD per axis of the noise on the labels output
  int min_cameras = 2;                     // cameras a marker needs to become a point and a label
  uint64_t seed = 1;

  // Throws OptionsError naming the field and the rule it breaks.
  void Validate() const;
};

// One marker's image in one camera-frame.
struct Projection {
  int marker = -1;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // exact (noise-free) position
  double radius_px = 0;
  bool visible = false;  // in view, in front, not occluded, not dropped
};

// One blob a centroid detector would report (noisy, merged, or a ghost).
struct SimulatedBlob {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // measured position
  double radius_px = 0;
  int marker = -1;  // the marker, -1 a ghost, -2 two or more merged markers
};

// A reconstructed 3D point with the blobs it came from.
struct SimulatedPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double residual_px = 0;
  double ray_distance_m = 0;
  int marker = -1;                               // -1 for a ghost point
  std::vector<std::pair<int, int>> camera_blob;  // (camera, blob index)
};

// Everything the studio observes in one frame.
struct FrameObservation {
  std::vector<Eigen::Vector3d> marker_in_world;      // truth, M
  std::vector<uint8_t> camera_missing;               // C: 1 when the camera-frame is lost
  std::vector<std::vector<Projection>> projections;  // C x M
  std::vector<std::vector<SimulatedBlob>> blobs;     // C x (blobs)
  std::vector<SimulatedPoint> points;                // shuffled order
};

// Simulates the studio for one frame of a trial: markers from forward
// kinematics of `truth_model` (the subject's markers where they really sit, with
// skin slide), projection, occlusion, dropouts, merges, ghosts, centroid noise,
// and points triangulated from the noisy blobs of the truly corresponding rays
// (an oracle triangulation). Deterministic for (options.seed, frame).
class Studio {
 public:
  Studio(const Model& truth_model, std::vector<Camera> cameras, const StudioOptions& options,
         Eigen::Vector3d volume_min, Eigen::Vector3d volume_max);

  FrameObservation Observe(int frame, const Eigen::VectorXd& q) const;

  const std::vector<Camera>& cameras() const { return cameras_; }

 private:
  bool Occluded(const std::vector<Eigen::Vector3d>& capsule_start,
                const std::vector<Eigen::Vector3d>& capsule_end, const Eigen::Vector3d& from,
                const Eigen::Vector3d& to) const;

  const Model& model_;
  std::vector<Camera> cameras_;
  StudioOptions options_;
  Eigen::Vector3d volume_min_, volume_max_;
};

// Perturbs every marker's offset by N(0, sd) per axis (skin slide for a trial).
Model PerturbMarkers(const Model& model, double sd_m, uint64_t seed);

}  // namespace mc
