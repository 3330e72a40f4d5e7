#include "core/util/tool_main.h"

#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/parallel.h"
#include "core/util/std_streams.h"
#include "mocap/version.h"

namespace mc {

void AddCommonOptions(CLI::App& app, CommonOptions* options) {
  app.set_version_flag("--version", std::string(app.get_name()) + " " + kVersion);
  app.add_option("--threads", options->threads,
                 "Worker threads (default: all " + std::to_string(DefaultThreadCount()) + " cores)")
      ->check(CLI::PositiveNumber);
  app.add_flag("-q,--quiet", options->quiet, "Only warnings and errors on stderr");
  app.add_flag("-v,--verbose", options->verbose, "Debug messages on stderr");
  app.footer(
      "Exit status: 0 success, 1 bad input or runtime error, 2 usage error.\n"
      "Logs and progress go to stderr; stdout carries data only.\n"
      "Pipelines: '-' as the input reads stdin and '-o -' writes stdout (whole files, built in\n"
      "memory: meant for the stage files from centroids on; give a frames file by path). A\n"
      "failing stage writes nothing to stdout, so the next one stops on 'empty input'.");
}

std::string CommandLineString(int argc, const char* const* argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    std::string arg = argv[i];
    bool plain = !arg.empty() && arg.find_first_not_of(
                                     "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                     "0123456789-_./=:,+@%") == std::string::npos;
    if (i > 0) line += ' ';
    if (plain) {
      line += arg;
    } else {
      line += '\'';
      for (char c : arg) line += (c == '\'') ? std::string("'\\''") : std::string(1, c);
      line += '\'';
    }
  }
  return line;
}

int RunTool(CLI::App& app, int argc, char** argv, CommonOptions* options,
            const std::function<void()>& body) {
  return RunTool(app, argc, argv, options, {}, body);
}

int RunTool(CLI::App& app, int argc, char** argv, CommonOptions* options,
            std::span<const FlagAlias> aliases, const std::function<void()>& body) {
  const std::string name = app.get_name();
  std::vector<std::string> warnings;
  const std::vector<std::string> args = RewriteFlagAliases(argc, argv, aliases, &warnings);
  for (const std::string& warning : warnings) {
    std::fprintf(stderr, "%s: warning: %s\n", name.c_str(), warning.c_str());
  }
  std::vector<const char*> rewritten = {argc > 0 ? argv[0] : name.c_str()};
  for (const std::string& arg : args) rewritten.push_back(arg.c_str());
  try {
    app.parse(static_cast<int>(rewritten.size()), rewritten.data());
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" with exit code 0 in CLI11.
    int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (options->threads <= 0) options->threads = DefaultThreadCount();
  if (options->quiet) SetLogLevel(LogLevel::kWarning);
  if (options->verbose) SetLogLevel(LogLevel::kDebug);
  try {
    // Fail before the work, not after it, when binary output would hit a terminal.
    if (const CLI::Option* output = app.get_option_no_throw("--output")) {
      for (const std::string& value : output->results()) {
        if (IsStdStreamPath(value)) RequireStdoutIsNotTerminal();
      }
    }
    body();
    return 0;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: usage error: %s\nRun '%s --help' for the options.\n", name.c_str(),
                 e.what(), name.c_str());
    return 2;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: error: %s\n", name.c_str(), e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: error: out of memory\n", name.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name.c_str(), e.what());
    return 1;
  }
}

}  // namespace mc
