#pragma once

// A flat JSON object written by hand: mc-eval prints one object per run, with
// string, integer, floating-point and boolean members in insertion order.

#include <cstdint>
#include <string>
#include <string_view>

#include "core/util/json_text.h"

namespace mc {

// Builds `{"key": value, ...}` on one line. A non-finite double is written as
// null (JSON has no NaN), so scripts see "no value" rather than a parse error.
class JsonObject {
 public:
  JsonObject& Add(std::string_view key, std::string_view value);
  JsonObject& Add(std::string_view key, const char* value) {
    return Add(key, std::string_view(value));
  }
  JsonObject& Add(std::string_view key, double value);
  JsonObject& Add(std::string_view key, int64_t value);
  JsonObject& Add(std::string_view key, int value) { return Add(key, static_cast<int64_t>(value)); }
  JsonObject& AddBool(std::string_view key, bool value);

  // The object, without a trailing newline.
  std::string str() const { return "{" + body_ + "}"; }

 private:
  void Key(std::string_view key);
  std::string body_;
};

}  // namespace mc
