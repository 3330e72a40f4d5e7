#include "tools/mc-calibrate/board_observations.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>

#include "core/util/error.h"

namespace mc {
namespace {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    if (!field.empty() && field.back() == '\r') field.pop_back();
    fields.push_back(field);
  }
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

// A CSV file with a header row: each named column's index, then rows.
class CsvTable {
 public:
  CsvTable(const std::string& path, const std::vector<std::string>& columns) : path_(path) {
    std::ifstream in(path);
    if (!in) {
      throw InputError(path, "", "cannot be opened", "check the path and the permissions");
    }
    std::string line;
    if (!std::getline(in, line)) throw InputError(path, "line 1", "the file is empty");
    const std::vector<std::string> header = SplitCsvLine(line);
    for (const std::string& name : columns) {
      int index = -1;
      for (size_t i = 0; i < header.size(); ++i) {
        if (header[i] == name) index = static_cast<int>(i);
      }
      if (index < 0) {
        throw InputError(path, "line 1", "the header has no column '" + name + "'",
                         "give caliscope's CSV as it writes it (header row first)");
      }
      index_.push_back(index);
    }
    int number = 1;
    while (std::getline(in, line)) {
      ++number;
      if (line.empty() || line == "\r") continue;
      rows_.push_back({number, SplitCsvLine(line)});
    }
  }

  size_t size() const { return rows_.size(); }
  int line(size_t row) const { return rows_[row].first; }
  // The value of the c-th requested column in a row, as a finite number.
  double Number(size_t row, int c) const {
    const std::vector<std::string>& fields = rows_[row].second;
    const int index = index_[c];
    const std::string text = index < static_cast<int>(fields.size()) ? fields[index] : "";
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value)) {
      throw InputError(
          path_, "line " + std::to_string(line(row)),
          "column " + std::to_string(index + 1) + " is '" + text + "', not a finite number",
          "repair or remove the line");
    }
    return value;
  }
  int Integer(size_t row, int c) const {
    const double value = Number(row, c);
    if (value != std::floor(value) || std::abs(value) > 1e9) {
      throw InputError(path_, "line " + std::to_string(line(row)),
                       "column " + std::to_string(index_[c] + 1) + " must be an integer",
                       "repair or remove the line");
    }
    return static_cast<int>(value);
  }

 private:
  std::string path_;
  std::vector<int> index_;
  std::vector<std::pair<int, std::vector<std::string>>> rows_;
};

}  // namespace

std::vector<BoardObservation> ReadCaliscopeCornerObservations(const std::string& path) {
  const CsvTable table(path, {"sync_index", "cam_id", "keypoint_id", "img_loc_x", "img_loc_y",
                              "obj_loc_x", "obj_loc_y", "obj_loc_z"});
  std::vector<BoardObservation> observations;
  std::set<std::tuple<int, int, int>> seen;
  for (size_t r = 0; r < table.size(); ++r) {
    BoardObservation o;
    o.sync_index = table.Integer(r, 0);
    o.camera = table.Integer(r, 1);
    o.corner = table.Integer(r, 2);
    o.pixel = Eigen::Vector2d(table.Number(r, 3), table.Number(r, 4));
    o.corner_in_board = Eigen::Vector3d(table.Number(r, 5), table.Number(r, 6), table.Number(r, 7));
    if (!seen.insert({o.sync_index, o.camera, o.corner}).second) {
      throw InputError(path, "line " + std::to_string(table.line(r)),
                       "corner " + std::to_string(o.corner) + " of camera " +
                           std::to_string(o.camera) + " at sync index " +
                           std::to_string(o.sync_index) + " appears twice",
                       "keep one observation per corner, camera and moment");
    }
    observations.push_back(o);
  }
  if (observations.empty()) {
    throw InputError(path, "", "holds no observations", "export caliscope's corner data again");
  }
  return observations;
}

TriangulatedCorners ReadCaliscopeTriangulatedCorners(const std::string& path) {
  const CsvTable table(path, {"sync_index", "keypoint_id", "x_coord", "y_coord", "z_coord"});
  TriangulatedCorners corners;
  for (size_t r = 0; r < table.size(); ++r) {
    const std::pair<int, int> key(table.Integer(r, 0), table.Integer(r, 1));
    const Eigen::Vector3d point(table.Number(r, 2), table.Number(r, 3), table.Number(r, 4));
    if (!corners.emplace(key, point).second) {
      throw InputError(path, "line " + std::to_string(table.line(r)),
                       "corner " + std::to_string(key.second) + " at sync index " +
                           std::to_string(key.first) + " appears twice",
                       "keep one point per corner and moment");
    }
  }
  return corners;
}

}  // namespace mc
