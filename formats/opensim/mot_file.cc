#include "formats/opensim/mot_file.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/util/error.h"
#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

std::vector<std::string> SplitWhitespace(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string token; in >> token;) out.push_back(token);
  return out;
}

}  // namespace

int Motion::ColumnIndex(const std::string& column) const {
  for (size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == column) return static_cast<int>(i);
  }
  return -1;
}

Motion ParseMot(const std::string& text, const std::string& source) {
  Motion motion;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  auto fail = [&](const std::string& problem, const std::string& remedy) {
    throw InputError(source, "line " + std::to_string(line_number), problem, remedy);
  };
  bool header_done = false, first = true;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (first) {
      motion.name = line;
      first = false;
    }
    if (line.rfind("inDegrees=", 0) == 0) motion.in_degrees = line.substr(10) == "yes";
    if (line == "endheader") {
      header_done = true;
      break;
    }
  }
  if (!header_done) fail("no 'endheader' line", "give an OpenSim .mot or .sto file");
  std::vector<std::string> names;
  while (names.empty() && std::getline(in, line)) {
    ++line_number;
    names = SplitWhitespace(line);
  }
  if (names.empty() || names[0] != "time") {
    fail("the column names do not start with 'time'", "give an OpenSim .mot file");
  }
  motion.columns.assign(names.begin() + 1, names.end());
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    ++line_number;
    const std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.empty()) continue;
    if (fields.size() != names.size()) {
      fail("row has " + std::to_string(fields.size()) + " values, the header " +
               std::to_string(names.size()) + " columns",
           "write one value per column");
    }
    std::vector<double> row;
    for (const std::string& field : fields) {
      char* end = nullptr;
      const double value = std::strtod(field.c_str(), &end);
      if (end == field.c_str() || *end != '\0') fail("'" + field + "' is not a number", "");
      row.push_back(value);
    }
    rows.push_back(std::move(row));
  }
  motion.values.resize(static_cast<int>(rows.size()), static_cast<int>(motion.columns.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    motion.time_s.push_back(rows[r][0]);
    for (size_t c = 0; c < motion.columns.size(); ++c) motion.values(r, c) = rows[r][c + 1];
  }
  return motion;
}

Motion ReadMotFile(const std::string& path) { return ParseMot(yaml::ReadTextFile(path), path); }

std::string MotToText(const Motion& motion) {
  std::string out = motion.name + "\nversion=1\nnRows=" + std::to_string(motion.time_s.size()) +
                    "\nnColumns=" + std::to_string(motion.columns.size() + 1) +
                    "\ninDegrees=" + (motion.in_degrees ? "yes" : "no") +
                    "\n\nUnits are S.I. units (second, meters, Newtons, ...)\n" +
                    (motion.in_degrees ? "Angles are in degrees.\n" : "Angles are in radians.\n") +
                    "\nendheader\ntime";
  for (const std::string& column : motion.columns) out += "\t" + column;
  out += "\n";
  char buffer[64];
  for (size_t r = 0; r < motion.time_s.size(); ++r) {
    std::snprintf(buffer, sizeof(buffer), "%.8f", motion.time_s[r]);
    out += buffer;
    for (int c = 0; c < motion.values.cols(); ++c) {
      std::snprintf(buffer, sizeof(buffer), "\t%.10g", motion.values(static_cast<int>(r), c));
      out += buffer;
    }
    out += "\n";
  }
  return out;
}

void WriteMotFile(const std::string& path, const Motion& motion) {
  yaml::WriteTextFileAtomically(path, MotToText(motion));
}

}  // namespace mc
