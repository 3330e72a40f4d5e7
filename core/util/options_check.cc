#include "core/util/options_check.h"

namespace mc {

void Require(bool ok, std::string_view options, std::string_view field, std::string_view rule) {
  if (!ok) ThrowOptionsError(options, field, rule);
}

void ThrowOptionsError(std::string_view options, std::string_view field, std::string_view rule) {
  std::string message(options);
  message += '.';
  message += field;
  message += ' ';
  message += rule;
  throw OptionsError(message);
}

}  // namespace mc
