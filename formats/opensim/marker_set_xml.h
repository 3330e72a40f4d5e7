#pragma once

// A model's markers as an OpenSim MarkerSet XML file (the format of
// gait2354_Scale_MarkerSet.xml): one <Marker> per marker with its body
// (socket_parent_frame /bodyset/<link>) and location in the body's frame, so
// that marker positions calibrated here (mc-calibrate subject) go back into
// OpenSim (Model > Marker set > Load, or the ScaleTool's marker set).

#include <string>

#include "core/kinematics/model.h"

namespace mc {

// Link frames are body frames for models read from .osim (osim_model.h), so
// the locations are OpenSim's. A marker on the root link of a model whose
// root is the ground is written on /ground.
std::string MarkerSetToOsimXml(const Model& model);

}  // namespace mc
