#include "core/util/json_text.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace mc {

std::string JsonEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
          out += buffer;
        } else {
          out += ch;
        }
    }
  }
  return out;
}

std::string JsonString(std::string_view text) { return "\"" + JsonEscape(text) + "\""; }

std::string JsonNumber(double value, int significant_digits) {
  if (!std::isfinite(value)) return "null";
  char text[48];
  std::snprintf(text, sizeof(text), "%.*g", significant_digits, value);
  return text;
}

std::string JsonNumberExact(double value) {
  if (!std::isfinite(value)) return "null";
  char text[32];
  std::snprintf(text, sizeof(text), "%.15g", value);
  if (std::strtod(text, nullptr) != value) std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

}  // namespace mc
