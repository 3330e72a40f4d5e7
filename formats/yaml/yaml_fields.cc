#include "formats/yaml/yaml_fields.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <yaml-cpp/eventhandler.h>

#include "core/util/atomic_file.h"
#include "core/util/error.h"

namespace mc::yaml {
namespace {

// Levenshtein distance, for "did you mean" suggestions.
int EditDistance(const std::string& a, const std::string& b) {
  std::vector<int> previous(b.size() + 1), current(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) previous[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    current[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int substitution = previous[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, substitution});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

std::string JoinKeys(const std::vector<std::string>& keys) {
  std::string out;
  for (size_t i = 0; i < keys.size(); ++i) {
    if (i > 0) out += ", ";
    out += keys[i];
  }
  return out;
}

// The scalar text, shortened for messages.
std::string Excerpt(const std::string& text) {
  if (text.size() <= 40) return text;
  return text.substr(0, 37) + "...";
}

bool LooksLikeNull(const std::string& lower) { return lower == "~" || lower == "null"; }

// Records where documents start and ignores everything else.
class DocumentCounter : public YAML::EventHandler {
 public:
  std::vector<YAML::Mark> starts;
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// True when yaml-cpp cannot find a second document after `document`, the
// first one of `text`: a block (not flow) mapping whose keys start in column
// 0 ends only where the scanner drops every indentation level, which it does
// only at the end of the text, at a '---' or '...' marker or at a '%'
// directive at the start of a line; with none of these (looked for at every
// line start, also inside scalars) the parse ends with the text.
bool CertainlyOneDocument(const Node& document, const std::string& text) {
  if (!document.IsMap() || document.Style() != YAML::EmitterStyle::Block) return false;
  if (document.Mark().line < 0 || document.Mark().column != 0) return false;
  // Not plain 8-bit text (a BOM, UTF-16 or UTF-32, which yaml-cpp converts).
  if (!text.empty() && static_cast<unsigned char>(text[0]) >= 0xEF) return false;
  if (text.find('\0') != std::string::npos) return false;
  auto starts_marker = [&](size_t i) {
    if (i >= text.size()) return false;
    if (text[i] == '%') return true;
    return (text[i] == '-' || text[i] == '.') && text.compare(i, 3, std::string(3, text[i])) == 0;
  };
  if (starts_marker(0)) return false;
  for (size_t i = 0; i < text.size(); ++i) {
    if ((text[i] == '\n' || text[i] == '\r') && starts_marker(i + 1)) return false;
  }
  return true;
}

// Plain decimal text ("-0.25", "1e-3") read by std::from_chars: yaml-cpp's
// decode goes through a std::stringstream (a tenth of a model's load). Both
// round correctly, so the value is the same; false for anything else (signs
// in front, specials, out of range, subnormal), which yaml-cpp then decides.
bool DecodeDecimal(const std::string& text, double* value) {
  if (text.empty() || text.size() > 64 || text[0] == '+') return false;
  for (const char c : text) {
    if (!std::isdigit(static_cast<unsigned char>(c)) && c != '-' && c != '+' && c != '.' &&
        c != 'e' && c != 'E') {
      return false;
    }
  }
  double parsed = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return false;
  if (parsed == 0) {
    // A zero only when every digit of the mantissa is 0 (not an underflow).
    if (text.find_first_of("123456789") < text.find_first_of("eE")) return false;
  } else if (!std::isnormal(parsed)) {
    return false;
  }
  *value = parsed;
  return true;
}

}  // namespace

bool DecodeDouble(const std::string& scalar, double* value) {
  return DecodeDecimal(scalar, value) || YAML::convert<double>::decode(YAML::Node(scalar), *value);
}

std::string Place(const YAML::Mark& mark) {
  if (mark.line < 0) return "line 1";
  return "line " + std::to_string(mark.line + 1) + ", column " + std::to_string(mark.column + 1);
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path, "", "cannot open the file for reading",
                     "check that the path exists and is readable");
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    throw InputError(path, "", "reading the file failed", "check the file and the disk");
  }
  return text.str();
}

void WriteTextFileAtomically(const std::string& path, const std::string& text) {
  AtomicOutputFile output(path);
  {
    std::ofstream out(output.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) {
      throw InputError(path, "", "cannot create the temporary file '" + output.temp_path() + "'",
                       "check that the directory is writable");
    }
    out << text;
    out.flush();
    if (!out) {
      throw InputError(path, "", "writing the file failed", "check the free disk space");
    }
  }
  output.Commit();
}

void Value::Fail(const std::string& problem, const std::string& remedy) const {
  throw InputError(*source_, Place(mark_), problem, remedy);
}

std::string Value::KindName() const {
  switch (node_.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "'" + Excerpt(node_.Scalar()) + "'";
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(node_.size());
    case YAML::NodeType::Map:
      return "a mapping";
  }
  return "something else";
}

std::string Value::AsString() const {
  if (!node_.IsScalar()) {
    Fail(what_ + " must be a text value, not " + KindName(),
         "write a single word or a quoted text");
  }
  return node_.Scalar();
}

std::string Value::AsName() const {
  std::string text = AsString();
  if (text.empty()) Fail(what_ + " is empty", "give it a non-empty name");
  return text;
}

double Value::AsDoubleOrInfinite() const {
  double value = 0;
  if (!node_.IsScalar() || !DecodeDouble(node_.Scalar(), &value)) {
    Fail(what_ + " must be a number, not " + KindName(), "write a decimal number such as 0.25");
  }
  if (std::isnan(value)) {
    Fail(what_ + " is NaN", "write a finite number");
  }
  return value;
}

double Value::AsDouble() const {
  const double value = AsDoubleOrInfinite();
  if (!std::isfinite(value)) {
    Fail(what_ + " is infinite (" + node_.Scalar() + ")", "write a finite number");
  }
  return value;
}

int Value::AsInt() const {
  int value = 0;
  if (!node_.IsScalar() || !YAML::convert<int>::decode(YAML::Node(node_.Scalar()), value)) {
    Fail(what_ + " must be an integer, not " + KindName(), "write a whole number such as 1024");
  }
  return value;
}

std::vector<Value> Value::AsSequence() const {
  if (!node_.IsSequence()) {
    Fail(what_ + " must be a list, not " + KindName(), "write a YAML list: [a, b] or '- a' lines");
  }
  std::vector<Value> items;
  items.reserve(node_.size());
  for (size_t i = 0; i < node_.size(); ++i) {
    const Node item = node_.Item(i);
    YAML::Mark mark = item.Mark();
    if (mark.line < 0) mark = mark_;
    items.emplace_back(source_, item, mark, what_ + " item " + std::to_string(i + 1));
  }
  return items;
}

std::vector<double> Value::AsDoubles(int count) const {
  if (!node_.IsSequence()) {
    Fail(what_ + " must be a list of " + std::to_string(count) + " numbers, not " + KindName(),
         "write [" + std::string(count == 3 ? "x, y, z" : "v1, v2, ...") + "]");
  }
  if (static_cast<int>(node_.size()) != count) {
    Fail(what_ + " has " + std::to_string(node_.size()) + " values; it needs " +
             std::to_string(count),
         "write exactly " + std::to_string(count) + " numbers");
  }
  std::vector<double> values;
  values.reserve(count);
  for (const Value& item : AsSequence()) values.push_back(item.AsDouble());
  return values;
}

Eigen::Vector3d Value::AsVector3() const {
  const std::vector<double> v = AsDoubles(3);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Map Value::AsMap(const std::vector<std::string>& allowed) const { return Map(*this, allowed); }

Map::Map(const Value& self, const std::vector<std::string>& allowed)
    : self_(self), what_(self.what()) {
  if (!self.node().IsMap()) {
    self.Fail(
        what_ + " must be a mapping (key: value lines or {key: value}), not " + self.KindName(),
        "write it as in formats/SPEC.md");
  }
  const Node& node = self.node();
  entries_.reserve(node.size());
  for (size_t i = 0; i < node.size(); ++i) {
    const Node key_node = node.Key(i);
    YAML::Mark key_mark = key_node.Mark();
    if (key_mark.line < 0) key_mark = self.mark();
    if (!key_node.IsScalar()) {
      throw InputError(self.source(), Place(key_mark), "a key in " + what_ + " is not a plain word",
                       "keys are words such as " + (allowed.empty() ? "name" : allowed[0]));
    }
    const std::string key = key_node.Scalar();
    if (const Entry* earlier = Find(key)) {
      throw InputError(self.source(), Place(key_mark),
                       "key '" + key + "' appears twice in " + what_ + " (first at line " +
                           std::to_string(earlier->key_mark.line + 1) + ")",
                       "keep one of them");
    }
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      const std::string suggestion = NearestName(key, allowed);
      std::string remedy = suggestion.empty() ? "" : "did you mean '" + suggestion + "'? ";
      remedy += "valid keys: " + JoinKeys(allowed);
      throw InputError(self.source(), Place(key_mark), "unknown key '" + key + "' in " + what_,
                       remedy);
    }
    entries_.push_back(Entry{key, key_mark, node.ValueAt(i)});
  }
}

void Map::set_what(const std::string& what) { what_ = what; }

const Map::Entry* Map::Find(const std::string& key) const {
  for (const Entry& entry : entries_) {
    if (entry.key == key) return &entry;
  }
  return nullptr;
}

bool Map::Has(const std::string& key) const { return Find(key) != nullptr; }

YAML::Mark Map::KeyMark(const std::string& key) const {
  const Entry* entry = Find(key);
  return entry ? entry->key_mark : self_.mark();
}

Value Map::Get(const std::string& key) const {
  const Entry* entry = Find(key);
  MC_CHECK(entry != nullptr) << "Map::Get('" << key << "') without Has()";
  // An empty value ("offset:" and nothing) has the mark of whatever follows;
  // point at the key instead.
  YAML::Mark mark = entry->value.Mark();
  if (mark.line < 0 || entry->value.IsNull()) mark = entry->key_mark;
  return Value(&self_.source(), entry->value, mark, entry->key_mark, "'" + key + "' of " + what_);
}

Value Map::Required(const std::string& key, const std::string& remedy) const {
  if (!Has(key)) {
    throw InputError(self_.source(), Place(self_.key_mark()), what_ + " has no '" + key + "'",
                     remedy.empty() ? "add '" + key + ": ...' (see formats/SPEC.md)" : remedy);
  }
  return Get(key);
}

std::string ItemName(const Value& item, const std::string& kind, int index,
                     const std::string& name_key) {
  if (item.node().IsMap()) {
    const Node name = item.node().Find(name_key);
    if (name.IsDefined() && name.IsScalar() && !name.Scalar().empty()) {
      return kind + " '" + name.Scalar() + "'";
    }
  }
  return kind + " " + std::to_string(index);
}

std::string NearestName(const std::string& name, const std::vector<std::string>& candidates) {
  auto lower = [](std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
  };
  std::string best_name;
  int best = 3;  // suggest only close matches
  for (const std::string& candidate : candidates) {
    const std::string a = lower(name), b = lower(candidate);
    // A prefix (frame_rate for frame_rate_hz) counts as one edit.
    const bool prefix =
        std::min(a.size(), b.size()) >= 3 && (a.rfind(b, 0) == 0 || b.rfind(a, 0) == 0);
    const int distance = a == b ? 0 : prefix ? 1 : EditDistance(name, candidate);
    if (distance < best && distance < static_cast<int>(candidate.size())) {
      best = distance;
      best_name = candidate;
    }
  }
  return best_name;
}

void ThrowFromYamlException(const YAML::Exception& e, const std::string& source) {
  std::string message = e.msg.empty() ? std::string(e.what()) : e.msg;
  throw InputError(source, Place(e.mark), "YAML syntax error: " + message,
                   "fix the YAML syntax (indentation, brackets, quotes, ':' after keys)");
}

Node LoadDocument(const std::string& text, const std::string& source) {
  Node document;
  std::vector<YAML::Mark> starts;
  try {
    std::istringstream stream(text);
    YAML::Parser parser(stream);
    YAML::Mark start;
    if (ReadNextDocument(&parser, &document, &start)) {
      starts.push_back(start);
      // At most one more document is looked for: yaml-cpp's LoadAll never
      // ends on some inputs (a lone ',' yields empty documents without end,
      // until memory runs out). Skipped where one document is certain.
      DocumentCounter counter;
      if (!CertainlyOneDocument(document, text) && parser.HandleNextDocument(counter)) {
        starts.push_back(counter.starts.at(0));
      }
    }
  } catch (const YAML::Exception& e) {
    ThrowFromYamlException(e, source);
  }
  if (!document.IsDefined() || document.IsNull()) {
    throw InputError(source, "line 1",
                     "the file holds no data (it is empty, or only comments or punctuation)",
                     "see formats/SPEC.md for the layout");
  }
  if (starts.size() > 1) {
    throw InputError(source, Place(starts[1]), "the file holds more than one YAML document",
                     "remove the '---' separator and what follows it");
  }
  return document;
}

Value DocumentValue(const Node& document, const std::string* source) {
  YAML::Mark mark = document.Mark();
  return Value(source, document, mark, "the file");
}

void CheckFormatHeader(const Map& top, const std::string& expected_format, int major,
                       const std::string& what_it_holds) {
  const Value format = top.Required(
      "format", "add 'format: " + expected_format + "' at the top (see formats/SPEC.md)");
  const std::string name = format.AsString();
  if (name != expected_format) {
    format.Fail("format is '" + name + "' but this reader reads '" + expected_format + "' (" +
                    what_it_holds + ")",
                "pass a " + expected_format + " file here, or correct the 'format' line");
  }
  const Value version = top.Required(
      "format_version", "add 'format_version: " + std::to_string(major) + "' after 'format'");
  const std::string text = version.AsString();
  // MAJOR or MAJOR.MINOR, digits only.
  const size_t dot = text.find('.');
  const std::string major_text = text.substr(0, dot);
  const std::string minor_text = dot == std::string::npos ? "0" : text.substr(dot + 1);
  auto all_digits = [](const std::string& s) {
    return !s.empty() && s.size() <= 6 &&
           std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
  };
  if (!all_digits(major_text) || !all_digits(minor_text)) {
    version.Fail("format_version '" + text + "' is not MAJOR.MINOR",
                 "write 'format_version: " + std::to_string(major) + "'");
  }
  const int file_major = std::stoi(major_text);
  if (file_major > major) {
    version.Fail("format_version " + text + " is newer than this reader, which reads version " +
                     std::to_string(major) + ".x of " + expected_format,
                 "use a newer mocap toolchain to read this file");
  }
  if (file_major < major) {
    version.Fail("format_version " + text + " is older than any version this reader knows (" +
                     std::to_string(major) + ".x)",
                 "rewrite the file in version " + std::to_string(major) + " (formats/SPEC.md)");
  }
}

std::string FormatDouble(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string FormatDoubles(const double* values, int count) {
  std::string out = "[";
  for (int i = 0; i < count; ++i) {
    if (i > 0) out += ", ";
    out += FormatDouble(values[i]);
  }
  return out + "]";
}

std::string FormatVector3(const Eigen::Vector3d& v) { return FormatDoubles(v.data(), 3); }

std::string FormatString(const std::string& text) {
  bool plain =
      !text.empty() && (std::isalpha(static_cast<unsigned char>(text[0])) || text[0] == '_');
  for (unsigned char c : text) {
    if (!(std::isalnum(c) || c == '_' || c == '-' || c == '.')) plain = false;
  }
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (LooksLikeNull(lower)) plain = false;
  if (plain) return text;
  std::string out = "\"";
  for (unsigned char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

}  // namespace mc::yaml
