#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <span>
#include <string>

#include "core/util/flag_aliases.h"

namespace mc {

// Options every tool has: --threads, -q, -v, --version (and CLI11's --help).
struct CommonOptions {
  int threads = 0;  // 0 until parsed; then all hardware threads unless --threads.
  bool quiet = false;
  bool verbose = false;
};

// Adds the common options to `app` and sets its description footer.
void AddCommonOptions(CLI::App& app, CommonOptions* options);

// The program's command line as one shell-quoted string, for provenance.
std::string CommandLineString(int argc, const char* const* argv);

// Parses the command line and runs `body`, mapping the outcome to the exit
// code every tool shares: 0 success, 1 bad data or a runtime failure (the
// message on stderr), 2 a usage error. Never lets an exception escape.
int RunTool(CLI::App& app, int argc, char** argv, CommonOptions* options,
            const std::function<void()>& body);
// The same, with the tool's old flag spellings (flag_aliases.h), rewritten to
// the new ones, with a warning, before parsing.
int RunTool(CLI::App& app, int argc, char** argv, CommonOptions* options,
            std::span<const FlagAlias> aliases, const std::function<void()>& body);

}  // namespace mc
