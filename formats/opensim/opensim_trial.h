#pragma once

// An OpenSim trial against a model read from .osim: OpenSim's poses (.mot
// rows) as our q, and a TRC frame's markers in the model's world.

#include <Eigen/Core>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"
#include "formats/opensim/mot_file.h"
#include "formats/trc/trc.h"

namespace mc {

// Row `row` of `motion` as the model's q: each column whose name is one of
// the model's coordinates (degrees to radians for rotations when
// motion.in_degrees); the others keep their default values. Returns how many
// of the model's coordinates the motion held.
int MotionRowToPose(const Motion& motion, int row, const Model& model, Eigen::VectorXd* q);

// The TRC frame nearest `time_s` (TRC times are often rounded to ms).
int NearestTrcFrame(const TrcFile& trc, double time_s);

// The model's markers in that TRC frame, in the model's (Z-up) world
// (WorldFromGround of the file's Y-up positions, metres); NaN rows for
// markers the file lacks or misses.
MarkerPositions TrcMarkers(const TrcFile& trc, int frame, const Model& model);

}  // namespace mc
