#pragma once

// The one validation contract of every Options struct (Ceres-like): a
// `void Validate() const` that throws OptionsError naming the struct, the
// field and the rule it broke, e.g. "TrackerOptions.outlier_ratio must be > 0",
// and, where the field is set by a flag, the flag ("(--outlier-mm)").
// A UsageError: options come from the command line, so RunTool exits 2.

#include <string>
#include <string_view>

#include "core/util/error.h"

namespace mc {

// A field of an Options struct broke its rule.
class OptionsError : public UsageError {
 public:
  using UsageError::UsageError;
};

// Throws OptionsError("<options>.<field> <rule>") unless `ok`.
//   Require(ratio > 0, "TrackerOptions", "outlier_ratio", "must be > 0");
void Require(bool ok, std::string_view options, std::string_view field, std::string_view rule);

// The same, unconditionally: for a rule whose text (with the value) costs an
// allocation, in a Validate() that runs per solve.
//   if (n < 1) ThrowOptionsError("MarkerIkOptions", "min_markers", "... " + std::to_string(n));
[[noreturn]] void ThrowOptionsError(std::string_view options, std::string_view field,
                                    std::string_view rule);

}  // namespace mc
