#pragma once

// The one validation contract of every Options struct (Ceres-like): a
// `void Validate() const` that throws OptionsError naming the struct, the
// field and the rule it broke, e.g. "TrackerOptions.outlier_ratio must be > 0".
// RunTool maps it to a usage error (exit 2): options come from the command
// line, so a broken rule is the caller's to fix.

#include <stdexcept>
#include <string>
#include <string_view>

namespace mc {

// A field of an Options struct broke its rule. An std::invalid_argument, so
// code and tests that catch that keep working.
class OptionsError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Throws OptionsError("<options>.<field> <rule>") unless `ok`.
//   Require(ratio > 0, "TrackerOptions", "outlier_ratio", "must be > 0");
void Require(bool ok, std::string_view options, std::string_view field, std::string_view rule);

}  // namespace mc
