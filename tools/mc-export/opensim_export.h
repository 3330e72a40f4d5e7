#pragma once

// mc-export's OpenSim outputs (export.h dispatches to them):
// - .mot: a pose file's poses as an OpenSim motion, one column per model
//   coordinate under its name (OpenSim's own for a model read from .osim),
//   rotations in degrees (inDegrees=yes), translations in metres, time as
//   OpenSim counts it (formats/opensim/osim_model.h: OpenSimFrameTime).
//   Frames without a usable pose are left out (OpenSim cannot read NaN).
// - .xml: the model's markers as an OpenSim MarkerSet (a model file, *.yaml
//   or *.osim, or a stage file that carries a model).

#include <cstdint>
#include <string>

#include "tools/mc-export/export.h"

namespace mc {

// Writes options.output_path; fills the summary's counts.
void RunOpenSimExport(const ExportOptions& options, ExportSummary* summary);

}  // namespace mc
