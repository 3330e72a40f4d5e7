#pragma once

#include "tools/mc-calibrate/subcommand.h"

namespace mc {

// `mc-calibrate intrinsics`: per-camera intrinsics from checkerboard or
// ChArUco images (intrinsics_run.h; README.md here).
Subcommand AddIntrinsicsCommand(CLI::App& parent, const CalibrateContext* context);

}  // namespace mc
