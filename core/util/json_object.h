#pragma once

// A JSON object written by hand, members in insertion order: mc-eval prints
// one per run; the calibration reports nest them (AddJson) and their lists
// (JsonArray).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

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
  // The shortest of 15 or 17 significant digits that reads back exactly.
  JsonObject& Add(std::string_view key, double value);
  // `significant_digits` as JsonNumber (printf %g).
  JsonObject& Add(std::string_view key, double value, int significant_digits);
  JsonObject& Add(std::string_view key, int64_t value);
  JsonObject& Add(std::string_view key, int value) { return Add(key, static_cast<int64_t>(value)); }
  JsonObject& AddBool(std::string_view key, bool value);
  // `json` as it is: a nested object's str(), an array, null.
  JsonObject& AddJson(std::string_view key, std::string_view json);

  // The object, without a trailing newline.
  std::string str() const { return "{" + body_ + "}"; }

 private:
  void Key(std::string_view key);
  std::string body_;
};

// `[v0, v1, ...]` of JSON values written already (objects' str(),
// JsonString, JsonNumber, nested arrays).
std::string JsonArray(const std::vector<std::string>& values);
// Each string quoted and escaped.
std::string JsonStringArray(const std::vector<std::string>& strings);

}  // namespace mc
