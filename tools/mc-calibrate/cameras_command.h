#pragma once

#include <vector>

#include "tools/mc-calibrate/subcommand.h"

namespace mc {

// `mc-calibrate cameras` (wand calibration with bundle adjustment) and
// `mc-calibrate intrinsics` (checkerboard/ChArUco per camera); issue 11,
// see README.md here.
std::vector<Subcommand> AddCamerasCommands(CLI::App& parent, const CalibrateContext* context);

}  // namespace mc
