#pragma once

// Calibration board files (YAML, `format: mc.board`): a checkerboard or a
// ChArUco board, as `mc-calibrate intrinsics` detects it.
//
//   format: mc.board
//   format_version: 1
//   type: checkerboard      # or charuco
//   columns: 9              # checkerboard: inner corners across; charuco: squares across
//   rows: 6                 # checkerboard: inner corners down;   charuco: squares down
//   square_size: 0.025      # m, side of one square
//   marker_size: 0.018      # m, charuco only: side of the ArUco marker in a white square
//   dictionary: DICT_4X4_50 # charuco only: OpenCV's predefined ArUco dictionary
//
// Reading is strict (formats/yaml): unknown keys, a wrong type, too few rows
// or columns, sizes <= 0, a marker not smaller than its square, an unknown
// dictionary or one with fewer markers than the board needs throw InputError
// with the file and the line.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mc {

enum class BoardType { kCheckerboard, kCharuco };

struct Board {
  BoardType type = BoardType::kCheckerboard;
  int columns = 9;
  int rows = 6;
  double square_size_m = 0.025;
  double marker_size_m = 0;  // charuco only
  std::string dictionary;    // charuco only, e.g. "DICT_4X4_50"
  int dictionary_id = -1;    // cv::aruco::PREDEFINED_DICTIONARY_NAME of `dictionary`

  // The corners a detector reports, in the board frame (z = 0, metres), by
  // corner id: checkerboard row-major over the inner corners (columns fastest);
  // charuco OpenCV's chessboard-corner order.
  std::vector<Eigen::Vector3d> CornersInBoard() const;
  int NumCorners() const;
  // Size of the board's printed area (m).
  double WidthM() const;
  double HeightM() const;
};

Board ReadBoardFile(const std::string& path);
Board ParseBoardYaml(const std::string& text, const std::string& source_name);
std::string BoardToYaml(const Board& board);

// OpenCV's predefined dictionary id of a name ("DICT_4X4_50"), -1 if unknown;
// `markers` gets its size.
int ArucoDictionaryId(const std::string& name, int* markers);

}  // namespace mc
