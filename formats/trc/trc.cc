#include "formats/trc/trc.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/util/atomic_file.h"
#include "core/util/error.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Trim(const std::string& s) {
  size_t begin = 0;
  size_t end = s.size();
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (begin < end && blank(s[begin])) ++begin;
  while (end > begin && blank(s[end - 1])) --end;
  return s.substr(begin, end - begin);
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Fields separated by tabs; a line without tabs is split on runs of spaces.
std::vector<std::string> Fields(const std::string& raw_line) {
  std::string line = raw_line;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> fields;
  if (line.find('\t') != std::string::npos) {
    size_t start = 0;
    while (true) {
      const size_t tab = line.find('\t', start);
      fields.push_back(Trim(line.substr(start, tab - start)));
      if (tab == std::string::npos) break;
      start = tab + 1;
    }
  } else {
    std::istringstream in(line);
    std::string field;
    while (in >> field) fields.push_back(field);
  }
  return fields;
}

bool ParseDouble(const std::string& s, double* value) {
  if (s.empty()) return false;
  const char* begin = s.data();
  if (*begin == '+') ++begin;
  const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), *value);
  return ec == std::errc() && end == s.data() + s.size();
}

bool IsNaNText(const std::string& s) {
  const std::string l = Lower(s);
  return l == "nan" || l == "-nan" || l == "+nan" || l == "-1.#ind" || l == "1.#qnan";
}

std::string Place(int line, int column = 0) {
  return "line " + std::to_string(line) + (column > 0 ? ", column " + std::to_string(column) : "");
}

}  // namespace

TrcFile ParseTrc(const std::string& text, const std::string& source,
                 const TrcReadOptions& options) {
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) lines.push_back(line);
  }
  TrcFile file;
  // The first word, not the first tab field: some writers put spaces between
  // PathFileType and its version ("PathFileType  4\t(X/Y/Z)...").
  std::string first_word;
  if (!lines.empty()) std::istringstream(lines[0]) >> first_word;
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw InputError(source, "line 1", "the file is empty", "give a TRC marker file");
  }
  if (first_word != "PathFileType") {
    throw InputError(source, "line 1",
                     "not a TRC file (the first line does not start with PathFileType)",
                     "give a TRC marker file");
  }
  if (lines.size() < 4) {
    throw InputError(source, "line " + std::to_string(lines.size()),
                     "the header ends after " + std::to_string(lines.size()) +
                         " line(s): a TRC file has 5 header lines (PathFileType, the keys, "
                         "their values, the marker names, X1 Y1 Z1 ...) before the data",
                     "give the complete file (it may have been cut short)");
  }
  const std::vector<std::string> keys = Fields(lines[1]);
  const std::vector<std::string> values = Fields(lines[2]);
  auto value_of = [&](const std::string& key, bool required) -> std::string {
    for (size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == key) {
        if (i < values.size() && !values[i].empty()) return values[i];
        break;
      }
    }
    if (required) {
      throw InputError(source, "line 3",
                       "no value for " + key + " (header line 2 names the fields)",
                       "write the header as DataRate CameraRate NumFrames NumMarkers Units ...");
    }
    return "";
  };
  auto number_of = [&](const std::string& key, bool required, double fallback) {
    const std::string s = value_of(key, required);
    if (s.empty()) return fallback;
    double v = 0;
    if (!ParseDouble(s, &v) || !std::isfinite(v)) {
      throw InputError(source, "line 3", key + " is '" + s + "', not a number", "fix the header");
    }
    return v;
  };
  file.data_rate_hz = number_of("DataRate", true, 0);
  if (!(file.data_rate_hz > 0)) {
    throw InputError(source, "line 3", "DataRate must be > 0", "give the frame rate in Hz");
  }
  file.camera_rate_hz = number_of("CameraRate", false, file.data_rate_hz);
  auto count_of = [&](const std::string& key) {
    const double v = number_of(key, false, -1);
    return v >= 0 && v < 1e9 && v == std::floor(v) ? static_cast<int>(v) : -1;
  };
  file.header_num_frames = count_of("NumFrames");
  file.header_num_markers = count_of("NumMarkers");
  file.units = value_of("Units", true);
  const std::string u = Lower(file.units);
  if (u == "mm")
    file.meters_per_unit = 1e-3;
  else if (u == "cm")
    file.meters_per_unit = 1e-2;
  else if (u == "m")
    file.meters_per_unit = 1.0;
  else if (u == "in")
    file.meters_per_unit = 0.0254;
  else {
    throw InputError(source, "line 3", "unknown Units '" + file.units + "'", "use mm, cm, m or in");
  }

  const std::vector<std::string> names = Fields(lines[3]);
  if (names.size() < 2 || names[0] != "Frame#" || Lower(names[1]) != "time") {
    throw InputError(source, "line 4", "the marker line must start with Frame# and Time",
                     "write line 4 as Frame#<tab>Time<tab>marker1<tab><tab><tab>marker2 ...");
  }
  for (size_t i = 2; i < names.size(); ++i) {
    if (!names[i].empty()) file.marker_names.push_back(names[i]);
  }
  const int m = file.num_markers();
  if (file.header_num_markers >= 0 && file.header_num_markers != m) {
    file.warnings.push_back("NumMarkers is " + std::to_string(file.header_num_markers) +
                            " but line 4 names " + std::to_string(m) +
                            " markers; the names are used");
  }

  // Line 5 holds X1 Y1 Z1 ...; data follow (after an optional blank line).
  int64_t previous_frame = std::numeric_limits<int64_t>::min();
  bool warned_unnamed = false;
  for (size_t li = 4; li < lines.size(); ++li) {
    const int line_number = static_cast<int>(li) + 1;
    std::vector<std::string> f = Fields(lines[li]);
    while (!f.empty() && f.back().empty()) f.pop_back();
    if (f.empty()) continue;
    if (li == 4 && (f[0].empty() || f[0][0] == 'X' || f[0][0] == 'x')) continue;  // X1 Y1 Z1
    double frame_value = 0;
    if (!ParseDouble(f[0], &frame_value) || frame_value != std::floor(frame_value) ||
        std::abs(frame_value) > 9e15) {
      throw InputError(source, Place(line_number, 1),
                       "the frame number is '" + f[0] + "', not an integer",
                       "each data row starts with its frame number");
    }
    const int64_t frame = static_cast<int64_t>(frame_value);
    if (frame <= previous_frame) {
      throw InputError(source, Place(line_number, 1),
                       "frame " + std::to_string(frame) + " does not follow frame " +
                           std::to_string(previous_frame),
                       "frame numbers must increase");
    }
    previous_frame = frame;
    double time = kNaN;
    if (f.size() > 1 && !f[1].empty() && !ParseDouble(f[1], &time)) {
      throw InputError(source, Place(line_number, 2), "the time is '" + f[1] + "', not a number",
                       "the second column is the time in seconds");
    }
    const size_t named_end = 2 + 3 * static_cast<size_t>(m);
    if (f.size() > named_end && (f.size() - named_end) % 3 != 0) {
      throw InputError(source, Place(line_number, static_cast<int>(f.size())),
                       "the row has " + std::to_string(f.size() - 2) +
                           " values after the time, not a multiple of 3",
                       "each marker needs X, Y and Z (blank fields for a missing one)");
    }
    file.frame_numbers.push_back(frame);
    file.times_s.push_back(time);
    for (int k = 0; k < m; ++k) {
      double xyz[3] = {kNaN, kNaN, kNaN};
      bool missing = false;
      for (int a = 0; a < 3; ++a) {
        const size_t column = 2 + 3 * static_cast<size_t>(k) + a;
        if (column >= f.size() || f[column].empty() || IsNaNText(f[column])) {
          missing = true;
          continue;
        }
        if (!ParseDouble(f[column], &xyz[a]) || !std::isfinite(xyz[a])) {
          throw InputError(
              source, Place(line_number, static_cast<int>(column) + 1),
              "'" + f[column] + "' is not a number (marker " + file.marker_names[k] + ")",
              "write a number, or leave the field blank for a missing marker");
        }
      }
      if (options.zero_is_missing && xyz[0] == 0 && xyz[1] == 0 && xyz[2] == 0) missing = true;
      for (int a = 0; a < 3; ++a) file.position.push_back(missing ? kNaN : xyz[a]);
    }
    // Values beyond the named markers (BTK's btk_Gait.trc has rows of up to
    // 105 points for 33 names) are kept as unnamed points.
    for (size_t column = named_end; column + 2 < f.size(); column += 3) {
      double xyz[3];
      bool missing = false;
      for (int a = 0; a < 3; ++a) {
        const std::string& field = f[column + a];
        if (field.empty() || IsNaNText(field)) {
          missing = true;
        } else if (!ParseDouble(field, &xyz[a]) || !std::isfinite(xyz[a])) {
          throw InputError(source, Place(line_number, static_cast<int>(column + a) + 1),
                           "'" + field + "' is not a number (an unnamed point)",
                           "write a number, or leave the field blank for a missing point");
        }
      }
      if (options.zero_is_missing && !missing && xyz[0] == 0 && xyz[1] == 0 && xyz[2] == 0) {
        missing = true;
      }
      if (!missing) file.unnamed_position.insert(file.unnamed_position.end(), xyz, xyz + 3);
    }
    file.unnamed_offsets.push_back(static_cast<int64_t>(file.unnamed_position.size() / 3));
    if (f.size() > named_end && !warned_unnamed) {
      warned_unnamed = true;
      file.warnings.push_back("line " + std::to_string(line_number) + " has values beyond the " +
                              std::to_string(m) +
                              " named markers; they are kept as unnamed points");
    }
  }
  if (file.header_num_frames >= 0 && file.header_num_frames != file.num_frames()) {
    file.warnings.push_back("NumFrames is " + std::to_string(file.header_num_frames) +
                            " but the file has " + std::to_string(file.num_frames()) +
                            " rows; the rows are used");
  }
  return file;
}

TrcFile ReadTrcFile(const std::string& path, const TrcReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the file", "check the path and its permissions");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseTrc(text.str(), path, options);
}

namespace {
std::string Shortest(double v) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  MC_CHECK(ec == std::errc());
  return std::string(buffer, end);
}
}  // namespace

std::string TrcText(const TrcWriteData& data) {
  const int m = static_cast<int>(data.marker_names.size());
  MC_CHECK(data.position_m.size() == static_cast<size_t>(data.num_frames) * m * 3)
      << "TrcWriteData: position_m has " << data.position_m.size() << " values";
  MC_CHECK(data.frame_rate_hz > 0);
  std::string out;
  const std::string rate = Shortest(data.frame_rate_hz);
  out += "PathFileType\t4\t(X/Y/Z)\t" + data.file_name + "\n";
  out +=
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNu"
      "mFrames\n";
  out += rate + "\t" + rate + "\t" + std::to_string(data.num_frames) + "\t" + std::to_string(m) +
         "\tmm\t" + rate + "\t" + std::to_string(data.first_frame) + "\t" +
         std::to_string(data.num_frames) + "\n";
  out += "Frame#\tTime";
  for (const std::string& name : data.marker_names) {
    MC_CHECK(!name.empty() && name.find_first_of("\t\r\n") == std::string::npos) << name;
    out += "\t" + name + "\t\t";
  }
  out += "\n\t";
  for (int k = 1; k <= m; ++k) {
    const std::string n = std::to_string(k);
    out += "\tX" + n + "\tY" + n + "\tZ" + n;
  }
  out += "\n\n";
  for (int t = 0; t < data.num_frames; ++t) {
    out += std::to_string(data.first_frame + t) + "\t" + Shortest(t / data.frame_rate_hz);
    for (int k = 0; k < m; ++k) {
      const double* p = &data.position_m[(static_cast<size_t>(t) * m + k) * 3];
      const bool missing = !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]);
      for (int a = 0; a < 3; ++a) out += missing ? "\t" : "\t" + Shortest(p[a] * 1000.0);
    }
    out += "\n";
  }
  return out;
}

void WriteTrcFile(const std::string& path, const TrcWriteData& data) {
  const std::string text = TrcText(data);
  AtomicOutputFile output(path);
  {
    std::ofstream stream(output.temp_path(), std::ios::binary);
    stream.write(text.data(), static_cast<std::streamsize>(text.size()));
    stream.flush();
    if (!stream)
      throw InputError(path, "", "cannot write the file", "check the disk and permissions");
  }
  output.Commit();
}

}  // namespace mc
