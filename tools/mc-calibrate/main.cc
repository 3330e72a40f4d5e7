// mc-calibrate: fits the studio (cameras) and the subject (model) to data.

#include <vector>

#include "core/util/tool_main.h"
#include "tools/mc-calibrate/cameras_command.h"
#include "tools/mc-calibrate/intrinsics_command.h"
#include "tools/mc-calibrate/subject_command.h"

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--calib", "--calibration"},
    {"--bvh-units", "--bvh-unit-m"},
    {"--report", "--report-out"},
};

int main(int argc, char** argv) {
  CLI::App app{
      "Calibrates what the other stages take as given: the cameras of the studio from a wand "
      "wave ('cameras', 'intrinsics'), and the subject's model (marker offsets, segment "
      "lengths) from labeled trials ('subject'). Run 'mc-calibrate COMMAND --help'.",
      "mc-calibrate"};
  mc::CommonOptions common;
  mc::AddCommonOptions(app, &common);
  app.require_subcommand(1);
  app.fallthrough();  // the common options may follow the subcommand
  mc::CalibrateContext context{&common, mc::CommandLineString(argc, argv)};
  std::vector<mc::Subcommand> commands = mc::AddCamerasCommands(app, &context);
  commands.push_back(mc::AddIntrinsicsCommand(app, &context));
  commands.push_back(mc::AddSubjectCommand(app, &context));
  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    for (const mc::Subcommand& command : commands) {
      if (command.app->parsed()) command.run();
    }
  });
}
