#pragma once

// The subject of a camera calibration trial: a wand of two or three collinear
// markers waved through the capture volume (mc-synth --wand).

#include <Eigen/Core>
#include <cstdint>

#include "core/kinematics/model.h"
#include "formats/calibration/wand_file.h"

namespace mc {

// One link "wand" on a free joint, its markers along the link's x axis, no
// capsule (a thin rod hides nothing).
Model WandModel(const Wand& wand);

struct WandWaveOptions {
  Eigen::Vector3d volume_min = Eigen::Vector3d(-1.5, -1.5, 0);
  Eigen::Vector3d volume_max = Eigen::Vector3d(1.5, 1.5, 2);
  double duration_s = 20;
  double frame_rate_hz = 30;
  double wand_length_m = 0.5;
  uint64_t seed = 1;
};

// T x 6 free-joint coordinates: the wand's first marker sweeps the volume on a
// Lissajous curve (three incommensurate frequencies, seeded phases) while the
// rod turns through every direction, as a person waving it would.
Eigen::MatrixXd WandWaveMotion(const WandWaveOptions& options);

}  // namespace mc
