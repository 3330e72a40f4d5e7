#include "core/util/json_text.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace mc {
namespace {

TEST(JsonText, StringsAreQuotedWithQuotesBackslashesAndControlCharactersEscaped) {
  EXPECT_EQ(JsonEscape("a\"b\\c\nd\te\x01\r"), "a\\\"b\\\\c\\nd\\te\\u0001\\r");
  EXPECT_EQ(JsonString("cam \"01\""), "\"cam \\\"01\\\"\"");
  EXPECT_EQ(JsonString("h\xc3\xa9"), "\"h\xc3\xa9\"");  // UTF-8 unchanged
}

TEST(JsonText, NumbersKeepTheirDigitsAndNonFiniteOnesAreNull) {
  EXPECT_EQ(JsonNumber(0.1525, 3), "0.152");
  EXPECT_EQ(JsonNumber(1.0 / 3), "0.3333333333");
  EXPECT_EQ(JsonNumber(std::numeric_limits<double>::quiet_NaN()), "null");
  EXPECT_EQ(JsonNumber(-std::numeric_limits<double>::infinity()), "null");
}

}  // namespace
}  // namespace mc
