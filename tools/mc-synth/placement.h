#pragma once

// Where mc-synth puts a recorded motion (a BVH clip, retargeted or not) in
// the rig's capture volume: its path moved horizontally and its lowest marker
// set on the floor, and whether every marker of every frame then stays
// inside the volume. A clip that leaves the volume is reported (by how much,
// on which side, from which frame), never left outside silently.

#include <Eigen/Core>
#include <string>

#include "core/kinematics/model.h"

namespace mc {

enum class Placement {
  // The mean root position at the volume's centre when the path then fits
  // horizontally (the placement of earlier versions); else the centre of the
  // path's bounding box, which fits whatever can fit. (Height is the floor's
  // and the clip's: no horizontal shift changes it.)
  kFit,
  kCentre,  // the centre of the path's bounding box (all markers, all frames)
  kMean,    // the mean root position, whether the path fits or not
  kNone,    // the clip's own horizontal position (set on the floor only)
};
bool ParsePlacement(const std::string& text, Placement* placement);
const char* ToString(Placement placement);

struct PlacementSummary {
  Placement used = Placement::kMean;                // kFit resolves to kMean or kCentre
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();  // world (m), added to the clip
  // The markers' box over all frames, after the shift (m, world).
  Eigen::Vector3d path_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d path_max = Eigen::Vector3d::Zero();
  // How far the path leaves the volume past each face (m, >= 0): below the
  // minimum and above the maximum of x, y, z.
  Eigen::Vector3d beyond_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d beyond_max = Eigen::Vector3d::Zero();
  int frames_outside = 0;  // frames with a marker outside the volume
  int first_outside = -1;  // the first of them (row), -1 when none
  int frames = 0;

  bool Fits() const { return frames_outside == 0; }
  bool FitsHorizontally() const {
    return beyond_min.head<2>().isZero() && beyond_max.head<2>().isZero();
  }
  // "fits the volume" or where and by how much it leaves it.
  std::string Report() const;
};

// Shifts `motion` (frames x DOF of `model`, whose root has translation
// coordinates) horizontally as `placement` says and vertically so that its
// lowest marker (centre) sits `marker_radius` above the floor (volume_min.z).
// The shift is a world vector; the root's translation coordinates are in its
// joint frame (a BVH root's is turned from Y-up to the Z-up world).
PlacementSummary PlaceInVolume(const Model& model, const Eigen::Vector3d& volume_min,
                               const Eigen::Vector3d& volume_max, double marker_radius,
                               Placement placement, Eigen::MatrixXd* motion);

// Where `motion` as it is leaves the volume (procedural motions, placed by
// their own parameters); summary.used is kNone and the shift zero.
PlacementSummary CheckInVolume(const Model& model, const Eigen::MatrixXd& motion,
                               const Eigen::Vector3d& volume_min,
                               const Eigen::Vector3d& volume_max);

}  // namespace mc
