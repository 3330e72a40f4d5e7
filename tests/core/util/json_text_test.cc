#include "core/util/json_text.h"

#include "core/util/json_object.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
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

TEST(JsonObject, MembersInOrderWithShortestExactNumbersAndNullForNaN) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  JsonObject json;
  json.Add("kind", "points").Add("rms_mm", 0.152).Add("frames", 300).Add("none", nan);
  json.AddBool("ok", true).Add("third", 1.0 / 3).Add("short", 1.0 / 3, 4);
  JsonObject grid;
  grid.Add("columns", 4).Add("rows", int64_t{3});
  json.AddJson("grid", grid.str()).AddJson("list", "[1, 2]").Add("say \"hi\"", "a\nb");
  EXPECT_EQ(json.str(),
            "{\"kind\": \"points\", \"rms_mm\": 0.152, \"frames\": 300, \"none\": null, "
            "\"ok\": true, \"third\": 0.33333333333333331, \"short\": 0.3333, "
            "\"grid\": {\"columns\": 4, \"rows\": 3}, \"list\": [1, 2], "
            "\"say \\\"hi\\\"\": \"a\\nb\"}");
  EXPECT_EQ(std::strtod("0.33333333333333331", nullptr), 1.0 / 3);
  EXPECT_EQ(JsonObject().str(), "{}");
}

TEST(JsonArray, ValuesInOrderAndStringsEscaped) {
  EXPECT_EQ(JsonArray({}), "[]");
  EXPECT_EQ(JsonArray({"1", JsonObject().Add("a", 2).str(), JsonArray({"3"})}),
            "[1, {\"a\": 2}, [3]]");
  EXPECT_EQ(JsonStringArray({"LFHD", "say \"hi\""}), "[\"LFHD\", \"say \\\"hi\\\"\"]");
}

}  // namespace
}  // namespace mc
