#pragma once

#include <string>
#include <vector>

#include "formats/stage/provenance.h"

namespace mc {

// The provenance every processing stage writes: creator, this build's
// version, the command line, the paths it read (empty ones, i.e. options not
// given, left out) and the history of each stage file among them, oldest
// first. `stage_inputs` are the stage files whose history goes forward (they
// are read again here for their provenance; a stage reading stdin passes "-",
// which is served from the cached bytes).
Provenance StageProvenance(const std::string& creator, const std::string& command_line,
                           const std::vector<std::string>& inputs,
                           const std::vector<std::string>& stage_inputs);

}  // namespace mc
