#pragma once

// Strict reading and exact writing of the project's YAML files (model, marker
// set, calibration). Every mistake becomes an InputError naming the file, the
// line (and column) and what is wrong; yaml-cpp's own exceptions are converted
// too, so no input crashes a reader.
//
// Its own library (mc_formats_yaml), shared by the subject and calibration
// readers, which do not depend on each other.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "formats/yaml/yaml_tree.h"

namespace mc::yaml {

// "line N, column M" (1-based) for a yaml-cpp mark, or "line 1" when the mark
// is unknown (an empty document).
std::string Place(const YAML::Mark& mark);

// The whole text of a file; InputError when it cannot be read.
std::string ReadTextFile(const std::string& path);

// Writes `text` to `path` atomically (a temporary beside it, then a rename).
void WriteTextFileAtomically(const std::string& path, const std::string& text);

class Map;

// A YAML value with where it came from and what it means ("offset of link
// 'hip_l'"), so that every accessor can say precisely what broke.
class Value {
 public:
  // `mark`: where the value is; `key_mark`: the line that introduces it (its
  // key, or the value itself for list items and the document), where a
  // mapping reports a key it lacks.
  Value(const std::string* source, Node node, YAML::Mark mark, std::string what)
      : Value(source, std::move(node), mark, mark, std::move(what)) {}
  Value(const std::string* source, Node node, YAML::Mark mark, YAML::Mark key_mark,
        std::string what)
      : source_(source),
        node_(std::move(node)),
        mark_(mark),
        key_mark_(key_mark),
        what_(std::move(what)) {}

  const Node& node() const { return node_; }
  const YAML::Mark& mark() const { return mark_; }
  const YAML::Mark& key_mark() const { return key_mark_; }
  const std::string& what() const { return what_; }
  const std::string& source() const { return *source_; }
  std::string place() const { return Place(mark_); }

  [[noreturn]] void Fail(const std::string& problem, const std::string& remedy) const;

  // A scalar, as written (quoted or not). Fails for a sequence, map or null.
  std::string AsString() const;
  // A non-empty scalar string.
  std::string AsName() const;
  // A finite number.
  double AsDouble() const;
  // A number that may also be .inf or -.inf (never .nan): limits.
  double AsDoubleOrInfinite() const;
  int AsInt() const;
  // A flow or block sequence of exactly `count` finite numbers.
  std::vector<double> AsDoubles(int count) const;
  Eigen::Vector3d AsVector3() const;
  // The elements of a sequence, each described as "<what> item <i>" (1-based).
  std::vector<Value> AsSequence() const;
  // A mapping whose keys must all be in `allowed`.
  Map AsMap(const std::vector<std::string>& allowed) const;

  // A short name of the YAML kind of the node: "a number", "a list", ...
  std::string KindName() const;

 private:
  const std::string* source_;
  Node node_;
  YAML::Mark mark_;
  YAML::Mark key_mark_;
  std::string what_;
};

// A mapping with its keys checked: each a scalar, none twice, each one of the
// allowed keys (a typo is reported with the nearest valid key and the list).
class Map {
 public:
  Map(const Value& self, const std::vector<std::string>& allowed);

  const Value& self() const { return self_; }
  // Renames what the map is ("link 'hip_l'" once its name is known).
  void set_what(const std::string& what);
  const std::string& what() const { return what_; }

  bool Has(const std::string& key) const;
  // The value under `key`; fails "<what> has no '<key>'" at the map's line.
  Value Required(const std::string& key, const std::string& remedy = "") const;
  // The value under `key`, described as "'<key>' of <what>"; only when Has(key).
  Value Get(const std::string& key) const;
  // The line of a key (for "defined at line N" notes).
  YAML::Mark KeyMark(const std::string& key) const;

 private:
  struct Entry {
    std::string key;
    YAML::Mark key_mark;
    Node value;
  };
  const Entry* Find(const std::string& key) const;

  Value self_;
  std::string what_;
  std::vector<Entry> entries_;
};

// Parses one YAML document (yaml-cpp's parser, yaml_tree.h's tree); converts
// parser errors (with their line) into InputError; refuses an empty text and
// a second document.
Node LoadDocument(const std::string& text, const std::string& source);

// The top-level mapping of a document, as a Value described as "the file".
Value DocumentValue(const Node& document, const std::string* source);

// Checks `format: <expected>` and `format_version` (MAJOR.MINOR or an integer
// MAJOR): any minor version of `major` is read, a newer major is refused.
void CheckFormatHeader(const Map& top, const std::string& expected_format, int major,
                       const std::string& what_it_holds);

// How to call the index-th (1-based) item of a list in messages: "<kind>
// '<name>'" when the item is a mapping with a text `name_key`, else
// "<kind> <index>".
std::string ItemName(const Value& item, const std::string& kind, int index,
                     const std::string& name_key = "name");

// The candidate closest to `name` by edit distance (at most 2 edits, a
// case-insensitive match, or one a prefix of the other), or "" when none is
// close: "did you mean" hints.
std::string NearestName(const std::string& name, const std::vector<std::string>& candidates);

// A scalar's text as a double exactly as yaml-cpp's convert<double>::decode
// reads a scalar node of that text (.inf, .nan included), faster for plain
// decimals; false when it is none.
bool DecodeDouble(const std::string& scalar, double* value);

// Converts a yaml-cpp exception raised while reading into an InputError.
[[noreturn]] void ThrowFromYamlException(const YAML::Exception& e, const std::string& source);

// Writing: the shortest text that reads back as exactly the same double;
// .inf, -.inf and .nan for the special values.
std::string FormatDouble(double value);
// "[a, b, c]".
std::string FormatDoubles(const double* values, int count);
std::string FormatVector3(const Eigen::Vector3d& v);
// A string as a YAML scalar: plain when that reads back as the same string,
// double-quoted (escaped) otherwise.
std::string FormatString(const std::string& text);

}  // namespace mc::yaml
