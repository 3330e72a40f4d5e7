#include "formats/yaml/yaml_fields.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace mc::yaml {
namespace {

// Writes `text` as the value of a key and reads it back as yaml-cpp sees it.
YAML::Node ReadBack(const std::string& text) { return YAML::Load("key: " + text)["key"]; }

TEST(YamlFields, DoublesReadBackBitForBit) {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> exponent(-300, 300);
  std::uniform_real_distribution<double> mantissa(-10, 10);
  std::vector<double> values = {0.0,
                                -0.0,
                                0.1,
                                1.0 / 3.0,
                                -2.5e-7,
                                1e300,
                                -1e-300,
                                0.06,
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::epsilon()};
  for (int i = 0; i < 20000; ++i) values.push_back(mantissa(rng) * std::pow(10.0, exponent(rng)));
  for (double value : values) {
    const std::string text = FormatDouble(value);
    const double back = ReadBack(text).as<double>();
    EXPECT_EQ(std::memcmp(&back, &value, sizeof(double)), 0) << text;
  }
  EXPECT_EQ(FormatDouble(0.06), "0.06");  // shortest form, not 0.059999999999999998
  EXPECT_EQ(FormatDouble(std::numeric_limits<double>::infinity()), ".inf");
  EXPECT_EQ(FormatDouble(-std::numeric_limits<double>::infinity()), "-.inf");
  EXPECT_TRUE(std::isinf(ReadBack("-.inf").as<double>()));
  const double values3[3] = {1, -0.5, 2e-9};
  EXPECT_EQ(FormatDoubles(values3, 3), "[1, -0.5, 2e-09]");
}

TEST(YamlFields, StringsReadBackUnchanged) {
  const std::string cases[] = {"pelvis",     "hip_l",   "Male:LASI", "with space",  "null",
                               "~",          "Null",    "true",      "1.5",         "-x",
                               "#comment",   "a\"b\\c", "tab\there", "line\nbreak", "",
                               "[not list]", "{x: 1}",  "é accent",  "*alias",      "&anchor",
                               "! tag",      "- item",  "key: v",    "100000",      "  pad  "};
  for (const std::string& s : cases) {
    const std::string text = FormatString(s);
    const YAML::Node node = ReadBack(text);
    ASSERT_TRUE(node.IsScalar()) << s << " -> " << text;
    EXPECT_EQ(node.Scalar(), s) << text;
  }
  EXPECT_EQ(FormatString("hip_l"), "hip_l");  // plain where plain is safe
  EXPECT_EQ(FormatString("null"), "\"null\"");
}

TEST(YamlFields, NearestName) {
  const std::vector<std::string> keys = {"name", "parent", "joint", "offset", "frame_rate_hz"};
  EXPECT_EQ(NearestName("ofset", keys), "offset");
  EXPECT_EQ(NearestName("Parent", keys), "parent");
  EXPECT_EQ(NearestName("frame_rate", keys), "frame_rate_hz");
  EXPECT_EQ(NearestName("colour", keys), "");
}

}  // namespace
}  // namespace mc::yaml
