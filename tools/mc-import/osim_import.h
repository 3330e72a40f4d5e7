#pragma once

// mc-import model.osim -o model.yaml: an OpenSim model (formats/opensim/
// osim_model.h) as an mc.model file (formats/SPEC.md), with its coupled axes
// and OpenSim's coordinate names, for the tools that read model YAML.

#include "tools/mc-import/import.h"

namespace mc {

void ImportOsim(const ImportOptions& options, ImportSummary* summary);

}  // namespace mc
