#pragma once

// The capture volume a calibration declares (capture_volume in the YAML):
// the box around the wand's path, grown face by face while the slab beyond
// a face is (nearly) all seen by at least `min_views` cameras (no nearer to
// a camera than `min_depth_m`, no farther than `reach` times the farthest
// wand marker from a camera: the working distance the wave showed). So a
// subject walking where the cameras see together is not cut off where the
// wand happened not to go, and the box stops short of the cameras, where few
// see. mc-triangulate bounds its search by it.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/camera.h"

namespace mc {

struct CaptureVolumeOptions {
  int min_views = 3;
  double min_depth_m = 0.3;
  double reach = 1.25;          // of the farthest wand marker's depth
  double cell_m = 0.1;          // sampling step
  double slab_coverage = 0.98;  // share of a slab's cells seen for its face to move out
  bool floor_known = false;     // a floor trial set the world: nothing below z = 0
};

struct CaptureVolume {
  bool found = false;  // no place seen by min_views cameras: none
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  // The box of the wand's markers, for comparison in the log.
  Eigen::Vector3d wand_min = Eigen::Vector3d::Zero(), wand_max = Eigen::Vector3d::Zero();
  int64_t samples_seen = 0;  // grid cells seen by min_views cameras (all of them, box or not)
  std::string Describe() const;
};

// `wand_markers_in_world`: the wand's marker positions over the wave.
CaptureVolume CaptureVolumeFromCameras(const std::vector<Camera>& cameras,
                                       const std::vector<Eigen::Vector3d>& wand_markers_in_world,
                                       const CaptureVolumeOptions& options);

}  // namespace mc
