// Placeholder registration until the subject calibration lands (issue 8).
#include "tools/mc-calibrate/subject_command.h"

#include "core/util/error.h"

namespace mc {

Subcommand AddSubjectCommand(CLI::App& parent, const CalibrateContext* /*context*/) {
  Subcommand command;
  command.app = parent.add_subcommand("subject", "Fit a model to a subject (not built yet)");
  command.run = [] { throw UsageError("'mc-calibrate subject' is not available in this build"); };
  return command;
}

}  // namespace mc
