#pragma once

// One subcommand of mc-calibrate: the CLI11 sub-app it registered and what to
// run when the command line chose it. Each subcommand lives in its own file
// (subject_command.cc, cameras_command.cc), so main.cc stays a dispatcher.
//
// Every subcommand NAME follows one pattern: Add<Name>Command registers it
// (NAME_command.{h,cc}), Calibrate<Name>Options holds what it runs with,
// RunCalibrate<Name> runs it and returns its summary, whose Report() is the
// text for stderr (cameras: wand_calibration.h; intrinsics: intrinsics_run.h;
// subject: subject_command.h).

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "core/util/tool_main.h"

namespace mc {

struct CalibrateContext {
  const CommonOptions* common = nullptr;  // parsed before run() is called
  std::string command_line;               // for provenance
};

struct Subcommand {
  CLI::App* app = nullptr;
  std::function<void()> run;
};

}  // namespace mc
