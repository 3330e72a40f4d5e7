#include "tools/mc-calibrate/board_file.h"

#include <array>

#include "formats/yaml/yaml_fields.h"

namespace mc {
namespace {

constexpr int kFormatMajor = 1;
const std::vector<std::string> kTopKeys = {"format", "format_version", "type",        "columns",
                                           "rows",   "square_size",    "marker_size", "dictionary"};

struct DictionaryName {
  const char* name;
  int id;  // cv::aruco::PREDEFINED_DICTIONARY_NAME
  int markers;
};
// OpenCV 4.6's predefined dictionaries, in the order of its enum.
constexpr std::array<DictionaryName, 21> kDictionaries = {{
    {"DICT_4X4_50", 0, 50},
    {"DICT_4X4_100", 1, 100},
    {"DICT_4X4_250", 2, 250},
    {"DICT_4X4_1000", 3, 1000},
    {"DICT_5X5_50", 4, 50},
    {"DICT_5X5_100", 5, 100},
    {"DICT_5X5_250", 6, 250},
    {"DICT_5X5_1000", 7, 1000},
    {"DICT_6X6_50", 8, 50},
    {"DICT_6X6_100", 9, 100},
    {"DICT_6X6_250", 10, 250},
    {"DICT_6X6_1000", 11, 1000},
    {"DICT_7X7_50", 12, 50},
    {"DICT_7X7_100", 13, 100},
    {"DICT_7X7_250", 14, 250},
    {"DICT_7X7_1000", 15, 1000},
    {"DICT_ARUCO_ORIGINAL", 16, 1024},
    {"DICT_APRILTAG_16h5", 17, 30},
    {"DICT_APRILTAG_25h9", 18, 35},
    {"DICT_APRILTAG_36h10", 19, 2320},
    {"DICT_APRILTAG_36h11", 20, 587},
}};

double PositiveLength(const yaml::Value& value, const std::string& what) {
  const double length = value.AsDouble();
  if (!(length > 0)) {
    value.Fail(what + " must be > 0 m (it is " + yaml::FormatDouble(length) + ")",
               "write the size in metres, e.g. 0.025 for 25 mm");
  }
  if (length > 2) {
    value.Fail(what + " is " + yaml::FormatDouble(length) + " m, larger than any board",
               "write the size in metres, not millimetres");
  }
  return length;
}

Board Parse(const std::string& text, const std::string& source) {
  const yaml::Node document = yaml::LoadDocument(text, source);
  const yaml::Map top = yaml::DocumentValue(document, &source).AsMap(kTopKeys);
  yaml::CheckFormatHeader(top, "mc.board", kFormatMajor, "a calibration board");
  Board board;
  const yaml::Value type = top.Required("type", "write 'type: checkerboard' or 'type: charuco'");
  const std::string type_name = type.AsName();
  if (type_name == "checkerboard") {
    board.type = BoardType::kCheckerboard;
  } else if (type_name == "charuco") {
    board.type = BoardType::kCharuco;
  } else {
    type.Fail("unknown board type '" + type_name + "'", "write checkerboard or charuco");
  }
  const bool charuco = board.type == BoardType::kCharuco;
  const int min_count = charuco ? 3 : 2;
  const char* counted = charuco ? "squares" : "inner corners";
  for (const char* key : {"columns", "rows"}) {
    const yaml::Value value = top.Required(key, std::string("give the board's ") + counted);
    const int count = value.AsInt();
    if (count < min_count || count > 200) {
      value.Fail(std::string(key) + " is " + std::to_string(count) + "; a " + type_name +
                     " board needs " + std::to_string(min_count) + " to 200 " + counted,
                 charuco ? "count the squares (black and white) along the side"
                         : "count the inner corners, where four squares meet, not the squares");
    }
    (std::string(key) == "columns" ? board.columns : board.rows) = count;
  }
  if (!charuco && board.columns == board.rows) {
    top.Get("rows").Fail("a square checkerboard (" + std::to_string(board.columns) + " x " +
                             std::to_string(board.rows) +
                             " inner corners) looks the same turned by 90 degrees",
                         "use a board with different corner counts across and down (e.g. 9 x 6)");
  }
  board.square_size_m = PositiveLength(
      top.Required("square_size", "give the side of one square in metres"), "square_size");
  if (charuco) {
    const yaml::Value marker =
        top.Required("marker_size", "give the side of the ArUco markers in metres");
    board.marker_size_m = PositiveLength(marker, "marker_size");
    if (board.marker_size_m >= board.square_size_m) {
      marker.Fail("marker_size (" + yaml::FormatDouble(board.marker_size_m) +
                      " m) must be smaller than square_size (" +
                      yaml::FormatDouble(board.square_size_m) + " m)",
                  "measure the black marker inside a white square, not the square");
    }
    const yaml::Value dictionary =
        top.Required("dictionary", "name OpenCV's ArUco dictionary, e.g. DICT_4X4_50");
    board.dictionary = dictionary.AsName();
    int markers = 0;
    board.dictionary_id = ArucoDictionaryId(board.dictionary, &markers);
    if (board.dictionary_id < 0) {
      std::vector<std::string> names;
      for (const DictionaryName& d : kDictionaries) names.push_back(d.name);
      const std::string nearest = yaml::NearestName(board.dictionary, names);
      dictionary.Fail("unknown ArUco dictionary '" + board.dictionary + "'",
                      nearest.empty() ? "use one of OpenCV's, e.g. DICT_4X4_50 or DICT_5X5_100"
                                      : "did you mean " + nearest + "?");
    }
    const int needed = board.columns * board.rows / 2;
    if (markers < needed) {
      dictionary.Fail(board.dictionary + " has " + std::to_string(markers) +
                          " markers; a board of " + std::to_string(board.columns) + " x " +
                          std::to_string(board.rows) + " squares needs " + std::to_string(needed),
                      "use a larger dictionary of the same bit size (e.g. DICT_4X4_100)");
    }
  } else {
    for (const char* key : {"marker_size", "dictionary"}) {
      if (top.Has(key)) {
        top.Get(key).Fail(std::string(key) + " is for charuco boards only",
                          "remove it, or write 'type: charuco'");
      }
    }
  }
  return board;
}

}  // namespace

int ArucoDictionaryId(const std::string& name, int* markers) {
  for (const DictionaryName& d : kDictionaries) {
    if (name == d.name) {
      if (markers) *markers = d.markers;
      return d.id;
    }
  }
  return -1;
}

int Board::NumCorners() const {
  return type == BoardType::kCharuco ? (columns - 1) * (rows - 1) : columns * rows;
}

std::vector<Eigen::Vector3d> Board::CornersInBoard() const {
  // Checkerboard corners from the first inner corner; ChArUco's from the
  // board's outer corner, so the first inner corner is one square in.
  const int across = type == BoardType::kCharuco ? columns - 1 : columns;
  const int down = type == BoardType::kCharuco ? rows - 1 : rows;
  const double offset = type == BoardType::kCharuco ? square_size_m : 0.0;
  std::vector<Eigen::Vector3d> corners;
  corners.reserve(across * down);
  for (int y = 0; y < down; ++y) {
    for (int x = 0; x < across; ++x) {
      corners.emplace_back(offset + x * square_size_m, offset + y * square_size_m, 0.0);
    }
  }
  return corners;
}

double Board::WidthM() const {
  return (type == BoardType::kCharuco ? columns : columns + 1) * square_size_m;
}
double Board::HeightM() const {
  return (type == BoardType::kCharuco ? rows : rows + 1) * square_size_m;
}

Board ParseBoardYaml(const std::string& text, const std::string& source_name) {
  try {
    return Parse(text, source_name);
  } catch (const YAML::Exception& e) {
    yaml::ThrowFromYamlException(e, source_name);
  }
}

Board ReadBoardFile(const std::string& path) {
  return ParseBoardYaml(yaml::ReadTextFile(path), path);
}

std::string BoardToYaml(const Board& board) {
  const bool charuco = board.type == BoardType::kCharuco;
  std::string out = "format: mc.board\nformat_version: 1\n";
  out += std::string("type: ") + (charuco ? "charuco" : "checkerboard") + "\n";
  out += "columns: " + std::to_string(board.columns) + "\n";
  out += "rows: " + std::to_string(board.rows) + "\n";
  out += "square_size: " + yaml::FormatDouble(board.square_size_m) + "\n";
  if (charuco) {
    out += "marker_size: " + yaml::FormatDouble(board.marker_size_m) + "\n";
    out += "dictionary: " + board.dictionary + "\n";
  }
  return out;
}

}  // namespace mc
