#include "core/util/flag_aliases.h"

#include <algorithm>

namespace mc {

std::vector<std::string> RewriteFlagAliases(int argc, const char* const* argv,
                                            std::span<const FlagAlias> aliases,
                                            std::vector<std::string>* warnings) {
  std::vector<std::string> args;
  std::vector<std::string_view> warned;
  bool options_ended = false;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--") options_ended = true;
    if (!options_ended && arg.starts_with("--")) {
      const std::string_view name = std::string_view(arg).substr(0, arg.find('='));
      for (const FlagAlias& alias : aliases) {
        if (name != alias.old_name) continue;
        if (std::find(warned.begin(), warned.end(), alias.old_name) == warned.end()) {
          warned.push_back(alias.old_name);
          warnings->push_back(std::string(alias.old_name) + " is an old spelling of " +
                              std::string(alias.new_name) + ": it still works, use " +
                              std::string(alias.new_name));
        }
        arg = std::string(alias.new_name) + arg.substr(name.size());
        break;
      }
    }
    args.push_back(std::move(arg));
  }
  return args;
}

}  // namespace mc
