#pragma once

// The subject of a floor trial: markers lying still at their world positions
// (an L-frame; mc-synth --static-markers).

#include "core/kinematics/model.h"
#include "formats/calibration/floor_file.h"

namespace mc {

// One link "floor_frame" on a free joint (held at the identity: q = 0), the
// markers at their world positions, no capsule.
Model StaticMarkersModel(const FloorFrame& floor);

}  // namespace mc
