#pragma once

// The pieces of JSON text the tools write by hand (reports, mc-eval's
// results): escaped strings and numbers, with null for what JSON cannot hold.

#include <string>
#include <string_view>

namespace mc {

// `text` as the inside of a JSON string: quotes, backslashes and control
// characters escaped; UTF-8 passes through unchanged.
std::string JsonEscape(std::string_view text);

// `text` as a quoted JSON string.
std::string JsonString(std::string_view text);

// `value` with `significant_digits` (printf %g), or null for NaN and
// infinity (JSON has neither: a script then sees "no value", not a parse error).
std::string JsonNumber(double value, int significant_digits = 10);

// `value` in the shortest of 15 or 17 significant digits that reads back
// exactly, or null as JsonNumber.
std::string JsonNumberExact(double value);

}  // namespace mc
