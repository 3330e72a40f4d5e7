#include "formats/calibration/toml_calibration.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

struct TomlValue {
  enum class Kind { kNumber, kString, kBool, kArray } kind = Kind::kNumber;
  double number = 0;
  std::string text;
  std::vector<TomlValue> items;
};

struct TomlEntry {
  TomlValue value;
  int line = 0;
};

struct TomlTable {
  std::string name;
  int line = 0;
  std::map<std::string, TomlEntry> entries;
};

std::string LinePlace(int line) { return "line " + std::to_string(line); }

class ValueParser {
 public:
  ValueParser(const std::string& text, const std::string& source, int line)
      : text_(text), source_(source), line_(line) {}

  TomlValue Parse() {
    TomlValue value = ParseValue();
    SkipSpace();
    if (pos_ != text_.size()) Fail("unexpected '" + text_.substr(pos_, 10) + "' after the value");
    return value;
  }

 private:
  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(source_, LinePlace(line_), problem,
                     "write numbers, \"strings\", true/false or [arrays] (OpenCV/Pose2Sim TOML)");
  }
  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  TomlValue ParseValue() {
    SkipSpace();
    if (pos_ >= text_.size()) Fail("a value is missing");
    TomlValue value;
    const char c = text_[pos_];
    if (c == '[') {
      value.kind = TomlValue::Kind::kArray;
      ++pos_;
      SkipSpace();
      while (pos_ < text_.size() && text_[pos_] != ']') {
        value.items.push_back(ParseValue());
        SkipSpace();
        if (pos_ < text_.size() && text_[pos_] == ',') {
          ++pos_;
          SkipSpace();
        } else if (pos_ < text_.size() && text_[pos_] != ']') {
          Fail("an array's items must be separated by commas");
        }
      }
      if (pos_ >= text_.size()) Fail("an array is not closed with ']'");
      ++pos_;
    } else if (c == '"' || c == '\'') {
      value.kind = TomlValue::Kind::kString;
      const size_t end = text_.find(c, pos_ + 1);
      if (end == std::string::npos) Fail("a string is not closed");
      value.text = text_.substr(pos_ + 1, end - pos_ - 1);
      pos_ = end + 1;
    } else if (text_.compare(pos_, 4, "true") == 0 || text_.compare(pos_, 5, "false") == 0) {
      value.kind = TomlValue::Kind::kBool;
      value.number = text_[pos_] == 't';
      pos_ += text_[pos_] == 't' ? 4 : 5;
    } else {
      const char* begin = text_.c_str() + pos_;
      char* end = nullptr;
      value.number = std::strtod(begin, &end);
      if (end == begin) Fail("'" + text_.substr(pos_, 10) + "' is not a value");
      if (!std::isfinite(value.number)) Fail("a number is not finite");
      pos_ += end - begin;
    }
    return value;
  }

  const std::string& text_;
  const std::string& source_;
  int line_;
  size_t pos_ = 0;
};

std::string StripComment(const std::string& line) {
  char quote = 0;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#') {
      return line.substr(0, i);
    }
  }
  return line;
}

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

int BracketDepth(const std::string& s) {
  int depth = 0;
  char quote = 0;
  for (char c : s) {
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[') {
      ++depth;
    } else if (c == ']') {
      --depth;
    }
  }
  return depth;
}

std::vector<TomlTable> ParseTables(const std::string& text, const std::string& source) {
  std::vector<TomlTable> tables(1);  // the root table
  std::istringstream in(text);
  std::string raw;
  int line_number = 0;
  while (std::getline(in, raw)) {
    ++line_number;
    std::string line = Trim(StripComment(raw));
    if (line.empty()) continue;
    if (line.front() == '[') {
      if (line.size() < 3 || line.back() != ']' || line[1] == '[') {
        throw InputError(source, LinePlace(line_number), "'" + line + "' is not a table header",
                         "write [name]");
      }
      TomlTable table;
      table.name = Trim(line.substr(1, line.size() - 2));
      table.line = line_number;
      tables.push_back(table);
      continue;
    }
    const size_t equals = line.find('=');
    if (equals == std::string::npos) {
      throw InputError(source, LinePlace(line_number), "'" + line + "' is not 'key = value'",
                       "write one key = value per line");
    }
    const std::string key = Trim(line.substr(0, equals));
    std::string value_text = line.substr(equals + 1);
    const int start_line = line_number;
    while (BracketDepth(value_text) > 0 && std::getline(in, raw)) {
      ++line_number;
      value_text += " " + StripComment(raw);
    }
    TomlEntry entry;
    entry.value = ValueParser(value_text, source, start_line).Parse();
    entry.line = start_line;
    if (!tables.back().entries.emplace(key, entry).second) {
      throw InputError(source, LinePlace(start_line), "duplicate key '" + key + "'",
                       "give each key once per table");
    }
  }
  return tables;
}

// Numbers of an array (nested arrays flattened row by row).
void Flatten(const TomlValue& value, std::vector<double>* out, bool* ok) {
  if (value.kind == TomlValue::Kind::kNumber) {
    out->push_back(value.number);
  } else if (value.kind == TomlValue::Kind::kArray) {
    for (const TomlValue& item : value.items) Flatten(item, out, ok);
  } else {
    *ok = false;
  }
}

std::vector<double> Numbers(const TomlTable& table, const std::string& key,
                            const std::vector<size_t>& allowed_counts, const std::string& source) {
  const auto it = table.entries.find(key);
  if (it == table.entries.end()) {
    throw InputError(source, LinePlace(table.line),
                     "camera [" + table.name + "] has no '" + key + "'",
                     "add it (OpenCV convention)");
  }
  std::vector<double> numbers;
  bool ok = true;
  Flatten(it->second.value, &numbers, &ok);
  bool count_ok = false;
  for (size_t n : allowed_counts) count_ok |= numbers.size() == n;
  if (!ok || !count_ok) {
    std::string counts;
    for (size_t n : allowed_counts) counts += (counts.empty() ? "" : " or ") + std::to_string(n);
    throw InputError(source, LinePlace(it->second.line),
                     "'" + key + "' of camera [" + table.name + "] has " +
                         std::to_string(numbers.size()) + " numbers; it needs " + counts,
                     "write it as OpenCV does");
  }
  return numbers;
}

Camera ReadCamera(const TomlTable& table, const std::string& source) {
  Camera camera;
  camera.id = table.name;
  for (const char* key : {"name", "cam_id"}) {
    const auto it = table.entries.find(key);
    if (it == table.entries.end()) continue;
    const TomlValue& v = it->second.value;
    if (v.kind == TomlValue::Kind::kString) camera.id = v.text;
    if (v.kind == TomlValue::Kind::kNumber) {
      std::ostringstream id;
      id << "cam" << static_cast<long long>(std::llround(v.number));
      camera.id = id.str();
    }
  }
  if (const auto it = table.entries.find("fisheye");
      it != table.entries.end() && it->second.value.kind == TomlValue::Kind::kBool &&
      it->second.value.number != 0) {
    throw InputError(source, LinePlace(it->second.line),
                     "camera [" + table.name + "] is a fisheye camera",
                     "recalibrate it with the pinhole model: this project's camera model is "
                     "OpenCV's pinhole model with k1 k2 p1 p2 k3");
  }
  const std::vector<double> size = Numbers(table, "size", {2}, source);
  camera.width = static_cast<int>(std::lround(size[0]));
  camera.height = static_cast<int>(std::lround(size[1]));
  const std::vector<double> k = Numbers(table, "matrix", {9}, source);
  camera.intrinsics.fx = k[0];
  camera.intrinsics.fy = k[4];
  camera.intrinsics.cx = k[2];
  camera.intrinsics.cy = k[5];
  if (std::abs(k[1]) > 1e-9 * k[0] || k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1 ||
      !(k[0] > 0 && k[4] > 0) || camera.width <= 0 || camera.height <= 0) {
    throw InputError(source, LinePlace(table.entries.at("matrix").line),
                     "camera [" + table.name +
                         "]: the matrix is not [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] with "
                         "fx, fy > 0 (or the size is not positive)",
                     "skew is not supported; write the camera matrix as OpenCV does");
  }
  const std::vector<double> d = Numbers(table, "distortions", {4, 5}, source);
  camera.intrinsics.k1 = d[0];
  camera.intrinsics.k2 = d[1];
  camera.intrinsics.p1 = d[2];
  camera.intrinsics.p2 = d[3];
  camera.intrinsics.k3 = d.size() == 5 ? d[4] : 0;
  const std::vector<double> r = Numbers(table, "rotation", {3, 9}, source);
  Eigen::Matrix3d rotation;
  if (r.size() == 3) {
    rotation = ExpSO3(Eigen::Vector3d(r[0], r[1], r[2]));
  } else {
    for (int i = 0; i < 9; ++i) rotation(i / 3, i % 3) = r[i];
    const double error =
        (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (error > 1e-6 || rotation.determinant() < 0) {
      throw InputError(source, LinePlace(table.entries.at("rotation").line),
                       "camera [" + table.name + "]: the rotation matrix is not a rotation",
                       "write an orthonormal matrix with determinant +1");
    }
    rotation = NearestRotation(rotation);
  }
  const std::vector<double> t = Numbers(table, "translation", {3}, source);
  const Rigid3d camera_from_world(rotation, Eigen::Vector3d(t[0], t[1], t[2]));
  camera.world_from_camera = camera_from_world.Inverse();
  return camera;
}

}  // namespace

Calibration ParseTomlCalibration(const std::string& text, const std::string& source_name) {
  Calibration calibration;
  for (const TomlTable& table : ParseTables(text, source_name)) {
    if (table.entries.find("matrix") == table.entries.end()) continue;
    Camera camera = ReadCamera(table, source_name);
    if (calibration.FindCamera(camera.id) >= 0) {
      throw InputError(source_name, LinePlace(table.line), "duplicate camera '" + camera.id + "'",
                       "give every camera its own name");
    }
    calibration.cameras.push_back(std::move(camera));
  }
  if (calibration.cameras.empty()) {
    throw InputError(source_name, "", "no camera table (one with a 'matrix') in the file",
                     "give an OpenCV/anipose/Pose2Sim or caliscope TOML calibration");
  }
  return calibration;
}

Calibration ReadTomlCalibrationFile(const std::string& path) {
  return ParseTomlCalibration(yaml::ReadTextFile(path), path);
}

namespace {

std::string TomlNumber(double value) {
  char text[40];
  std::snprintf(text, sizeof(text), "%.17g", value);
  std::string out = text;
  // TOML floats need a '.' or an exponent.
  if (out.find_first_of(".eEn") == std::string::npos) out += ".0";
  return out;
}

std::string TomlArray(std::initializer_list<double> values) {
  std::string out = "[";
  for (double v : values) out += (out.size() > 1 ? ", " : " ") + TomlNumber(v);
  return out + "]";
}

std::string TomlString(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string CalibrationToToml(const Calibration& calibration) {
  std::string out;
  std::set<std::string> tables;
  for (const Camera& camera : calibration.cameras) {
    std::string table = camera.id;
    for (char& c : table) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') c = '_';
    }
    // Ids that differ only in the replaced characters still get their own table.
    const std::string base = table;
    for (int n = 2; !tables.insert(table).second; ++n) table = base + "_" + std::to_string(n);
    const CameraIntrinsics& k = camera.intrinsics;
    const Rigid3d camera_from_world = camera.camera_from_world();
    const Eigen::Vector3d r = LogSO3(camera_from_world.RotationMatrix());
    const Eigen::Vector3d& t = camera_from_world.translation;
    out += "[" + table + "]\n";
    out += "name = " + TomlString(camera.id) + "\n";
    out += "size = " + TomlArray({double(camera.width), double(camera.height)}) + "\n";
    out += "matrix = [ " + TomlArray({k.fx, 0.0, k.cx}) + ", " + TomlArray({0.0, k.fy, k.cy}) +
           ", " + TomlArray({0.0, 0.0, 1.0}) + "]\n";
    out += "distortions = " +
           (k.k3 != 0 ? TomlArray({k.k1, k.k2, k.p1, k.p2, k.k3})
                      : TomlArray({k.k1, k.k2, k.p1, k.p2})) +
           "\n";
    out += "rotation = " + TomlArray({r.x(), r.y(), r.z()}) + "\n";
    out += "translation = " + TomlArray({t.x(), t.y(), t.z()}) + "\n";
    out += "fisheye = false\n\n";
  }
  out += "[metadata]\nadjusted = false\nerror = 0.0\n";
  return out;
}

void WriteTomlCalibrationFile(const std::string& path, const Calibration& calibration) {
  yaml::WriteTextFileAtomically(path, CalibrationToToml(calibration));
}

}  // namespace mc
