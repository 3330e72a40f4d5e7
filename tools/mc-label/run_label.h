#pragma once

// mc-label's file-level driver around LabelPoints (pipeline/labeling/label.h).

#include "pipeline/labeling/label.h"

namespace mc {

// Reads the files, labels, writes the labels file atomically with the model
// (and calibration) copied in. Throws InputError naming the file for bad
// input: not a points file, no calibration and no --up/--calib, a model with
// fewer than 3 markers, a trial where the subject never appears.
LabelSummary RunLabel(const LabelOptions& options);

}  // namespace mc
