#pragma once

#include <string>

#include "core/kinematics/model.h"

namespace mc {

// A model file of either kind, by its name: an OpenSim model (*.osim,
// osim_model.h) or an mc.model YAML file (formats/subject/model_file.h).
Model ReadAnyModelFile(const std::string& path);

}  // namespace mc
