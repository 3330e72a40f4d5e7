#pragma once

// `mc-calibrate cameras --refine STUDIO.yaml`: the bundle adjustment starts
// from an existing calibration instead of the essential matrix, and the result
// is compared with it camera by camera. The wand only fixes the scale, so the
// new cameras come out in a gauge of their own; the rigid transform into the
// previous world frame is fitted robustly to the cameras that did not move
// (a consensus over the per-camera transforms, then a least-squares fit to the
// agreeing cameras), and every camera whose centre or orientation differs
// beyond the thresholds after that is reported as moved. The refined
// calibration keeps the previous world frame (origin, axes, up).

#include <array>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "formats/calibration/calibration_file.h"

namespace mc {

struct CameraMoveOptions {
  // A camera moved when its centre shifted by more than moved_mm or it turned
  // by more than moved_deg. The defaults sit a few times above what two
  // calibrations of an unmoved studio differ by (~0.5 mm, ~0.02 deg).
  double moved_mm = 2.0;
  double moved_deg = 0.05;

  // Throws UsageError naming the field and the rule it breaks.
  void Validate() const;
};

struct CameraMove {
  std::string id;
  double shift_mm = 0;      // centre, in the previous world frame
  double rotation_deg = 0;  // angle of the relative rotation
  bool moved = false;
};

struct CameraMoves {
  std::vector<CameraMove> cameras;     // in the order of the new cameras
  int unmoved = 0;                     // the cameras the world frame was fitted to
  double moved_mm = 0, moved_deg = 0;  // the thresholds used
};

// The cameras of `previous` in the order and with the image sizes of the
// trial's cameras (`ids`, `sizes`), poses and intrinsics included. Throws
// InputError naming `previous_path` and the camera when one is missing or its
// image size differs.
std::vector<Camera> PreviousCameras(const Calibration& previous, const std::string& previous_path,
                                    const std::vector<std::string>& ids,
                                    const std::vector<std::array<int, 2>>& sizes);

// The rigid transform previous_world_from_new_world fitted to the cameras
// that did not move, and the moves. `refined[i]` and `previous[i]` are the
// same camera.
Rigid3d AlignToPreviousCameras(const std::vector<Camera>& refined,
                               const std::vector<Camera>& previous,
                               const CameraMoveOptions& options, CameraMoves* moves);

}  // namespace mc
