#include "formats/yaml/yaml_fields.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "core/util/error.h"
#include "tests/support/test_support.h"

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

// The place of the second document of `text`, or "" when LoadDocument reads
// it as one document.
std::string SecondDocumentPlace(const std::string& text) {
  try {
    LoadDocument(text, "t.yaml");
  } catch (const InputError& e) {
    EXPECT_NE(e.problem().find("more than one YAML document"), std::string::npos) << e.what();
    return e.place();
  }
  return "";
}

// LoadDocument skips its second parse where one document is certain (a
// mapping from column 0, no '---', '...' or '%' at a line start): both sides
// of that line.
TEST(YamlFields, SecondDocumentFoundWithAndWithoutTheShortcut) {
  EXPECT_EQ(SecondDocumentPlace("a: 1\nb: [1, 2]\nc: |\n  x --- y\n"), "");
  EXPECT_EQ(SecondDocumentPlace("a: 1\n---\nb: 2\n"), "line 2, column 1");
  EXPECT_EQ(SecondDocumentPlace("a: 1\r\n---\r\nb: 2\r\n"), "line 2, column 1");
  EXPECT_EQ(SecondDocumentPlace("---\na: 1\n...\nb: 2\n"), "line 4, column 1");
  EXPECT_EQ(SecondDocumentPlace("a: 1\n%YAML 1.2\n---\nb: 2\n"), "line 3, column 1");
  // An indented first mapping ends at a key in column 0: a second document.
  EXPECT_EQ(SecondDocumentPlace("  a: 1\nb: 2\n"), "line 2, column 1");
  // A flow mapping ends at its brace; what follows is another document.
  EXPECT_EQ(SecondDocumentPlace("{a: 1}\nb: 2\n"), "line 2, column 1");
  // A block scalar may hold '---' in column 0 only by ending the document.
  EXPECT_EQ(SecondDocumentPlace("a: |\n  x\n--- b\n"), "line 3, column 1");
}

// DecodeDouble reads every scalar as yaml-cpp's own decode does: the same
// acceptance and the same bits.
TEST(YamlFields, DecodeDoubleAgreesWithYamlCpp) {
  std::vector<std::string> texts = {"0",
                                    "-0",
                                    "0.0",
                                    "1",
                                    "-1.5",
                                    "007",
                                    ".5",
                                    "5.",
                                    "1e5",
                                    "1E+5",
                                    "1e-5",
                                    "-2.5e-7",
                                    "+1",
                                    "+.5",
                                    "--1",
                                    "1-2",
                                    "1e",
                                    "e5",
                                    ".",
                                    "-",
                                    "",
                                    "1e999",
                                    "-1e999",
                                    "1e-320",
                                    "1e-400",
                                    "0e5",
                                    "1.5.2",
                                    ".inf",
                                    "-.inf",
                                    ".nan",
                                    ".NaN",
                                    "inf",
                                    "nan",
                                    "0x10",
                                    "1_000",
                                    " 1",
                                    "1 ",
                                    "1,5",
                                    "1e+",
                                    "4.9e-324",
                                    "2.2250738585072014e-308",
                                    "1.7976931348623157e308",
                                    "1.7976931348623159e308",
                                    "00000000000000000000000000001"};
  std::mt19937_64 rng(9);
  std::uniform_int_distribution<int> exponent(-320, 310);
  std::uniform_real_distribution<double> mantissa(-10, 10);
  for (int i = 0; i < 5000; ++i) {
    texts.push_back(FormatDouble(mantissa(rng) * std::pow(10.0, exponent(rng))));
    std::string digits;
    for (int k = 0; k < 1 + static_cast<int>(rng() % 25); ++k)
      digits += "0123456789.e-"[rng() % 13];
    texts.push_back(digits);
  }
  for (const std::string& text : texts) {
    const YAML::Node node(text);
    double ours = 0, theirs = 0;
    const bool ours_ok = DecodeDouble(text, &ours);
    const bool theirs_ok = YAML::convert<double>::decode(node, theirs);
    ASSERT_EQ(ours_ok, theirs_ok) << "'" << text << "'";
    if (ours_ok && !std::isnan(theirs)) {
      EXPECT_EQ(std::memcmp(&ours, &theirs, sizeof(double)), 0) << "'" << text << "'";
    }
  }
  const std::string source = "list.yaml";
  const Value list(&source, LoadDocument("key: [1, 2]", source).Find("key"), YAML::Mark(), "key");
  EXPECT_THROW(list.AsDouble(), InputError);
}

// The tree LoadDocument builds from the parser's events holds what
// yaml-cpp's own node tree (YAML::Load) holds: the same kinds, marks, texts,
// styles and children in the same order, aliases as their anchored node.
void ExpectSameTree(const Node& ours, const YAML::Node& theirs, const std::string& where) {
  ASSERT_EQ(ours.Type(), theirs.Type()) << where;
  EXPECT_EQ(ours.Mark().line, theirs.Mark().line) << where;
  EXPECT_EQ(ours.Mark().column, theirs.Mark().column) << where;
  EXPECT_EQ(ours.Mark().pos, theirs.Mark().pos) << where;
  if (theirs.IsScalar()) {
    EXPECT_EQ(ours.Scalar(), theirs.Scalar()) << where;
  }
  if (theirs.IsMap() || theirs.IsSequence()) {
    EXPECT_EQ(ours.Style(), theirs.Style()) << where;
  }
  ASSERT_EQ(ours.size(), theirs.size()) << where;
  size_t i = 0;
  for (auto it = theirs.begin(); it != theirs.end(); ++it, ++i) {
    if (theirs.IsSequence()) {
      ExpectSameTree(ours.Item(i), *it, where + "[" + std::to_string(i) + "]");
    } else {
      ExpectSameTree(ours.Key(i), it->first, where + " key " + std::to_string(i));
      ExpectSameTree(ours.ValueAt(i), it->second, where + " value " + std::to_string(i));
    }
  }
}

TEST(YamlFields, TreeHoldsWhatYamlCppsTreeHolds) {
  std::vector<std::string> texts = {
      "a: 1\nb: [1, 2.5, -.inf]\nc: {x: ~, y: null, z: }\n",
      "list:\n  - name: a\n    v: [1, 2]\n  - {name: b}\n  -\n  - 'q'\n",
      "base: &b {x: 1, y: [2, 3]}\nuse: *b\nseq: &s [a, *b]\nmore: *s\n",
      "k: \"quoted \\\"x\\\"\"\nm: |\n  block\n  text\nn: >\n  folded\n",
      "dup: 1\ndup: 2\n? [complex, key]\n: value\n",
      "# only a comment\nx: 1 # trailing\n",
      "[1, 2, 3]\n",
      "plain scalar\n",
  };
  for (const char* model : {"human41.yaml", "human115.yaml", "studio10.yaml"}) {
    texts.push_back(ReadTextFile(test::Models(model)));
  }
  for (const std::string& text : texts) {
    const std::string source = "tree.yaml";
    ExpectSameTree(LoadDocument(text, source), YAML::Load(text), text.substr(0, 30));
  }
  // A key a mapping lacks is undefined, as yaml-cpp's const operator[] gives.
  const Node document = LoadDocument("a: 1\n[x]: 2\n", "find.yaml");
  EXPECT_EQ(document.Find("a").Scalar(), "1");
  EXPECT_FALSE(document.Find("b").IsDefined());
  EXPECT_FALSE(document.Find("a").Find("a").IsDefined());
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
