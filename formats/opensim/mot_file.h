#pragma once

// OpenSim motion files (.mot, "Coordinates" storage version 1): a header
// ending in "endheader", a tab-separated row of column names starting with
// "time", then one row per frame. inDegrees=yes: rotational coordinates in
// degrees, translations in metres.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mc {

struct Motion {
  std::string name = "Coordinates";
  bool in_degrees = true;
  std::vector<std::string> columns;  // without "time"
  std::vector<double> time_s;
  Eigen::MatrixXd values;  // frames x columns, as in the file

  int ColumnIndex(const std::string& column) const;  // -1 if absent
};

// Throws InputError naming the file and line for anything malformed.
Motion ReadMotFile(const std::string& path);
Motion ParseMot(const std::string& text, const std::string& source_name);
std::string MotToText(const Motion& motion);
// Written atomically (a temporary name, renamed when complete).
void WriteMotFile(const std::string& path, const Motion& motion);

}  // namespace mc
