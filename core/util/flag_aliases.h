#pragma once

// Old spellings of command-line flags: when a flag is renamed (one spelling
// per concept, units in the name: README "Flags"), its old name keeps
// working as a hidden alias: RunTool rewrites it to the new one before
// parsing, and says so on stderr once per run. --help shows only the new one.

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mc {

struct FlagAlias {
  std::string_view old_name;  // "--calib"
  std::string_view new_name;  // "--calibration"
};

// argv[1..] with every old spelling (`--old` or `--old=value`) replaced by
// its new one, up to a `--` that ends the options. `warnings` gets one line
// per old spelling used (once, however often it appears).
std::vector<std::string> RewriteFlagAliases(int argc, const char* const* argv,
                                            std::span<const FlagAlias> aliases,
                                            std::vector<std::string>* warnings);

}  // namespace mc
