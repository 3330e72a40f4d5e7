#pragma once

#include "tools/mc-calibrate/subcommand.h"

namespace mc {

// `mc-calibrate subject`: fits a template model's marker offsets and segment
// lengths to a subject's labeled trials (issue 8; see README.md here).
Subcommand AddSubjectCommand(CLI::App& parent, const CalibrateContext* context);

}  // namespace mc
