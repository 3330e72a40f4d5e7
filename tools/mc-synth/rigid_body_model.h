#pragma once

// A model of one rigid object (a wand, a floor frame): the subjects of
// calibration trials.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/model.h"

namespace mc {

// One link named `name` on a free joint (q = 0 holds it at the identity), a
// marker per name at its position in the link frame, no capsule.
Model RigidBodyModel(const std::string& name, const std::vector<std::string>& marker_names,
                     const std::vector<Eigen::Vector3d>& marker_in_link);

}  // namespace mc
