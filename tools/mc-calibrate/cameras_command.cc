// Placeholder registration until the camera calibration lands (issue 11).
#include "tools/mc-calibrate/cameras_command.h"

#include "core/util/error.h"

namespace mc {

std::vector<Subcommand> AddCamerasCommands(CLI::App& parent, const CalibrateContext* /*context*/) {
  Subcommand command;
  command.app = parent.add_subcommand("cameras", "Wand calibration (not built yet)");
  command.run = [] { throw UsageError("'mc-calibrate cameras' is not available in this build"); };
  return {command};
}

}  // namespace mc
