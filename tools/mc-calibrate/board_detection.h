#pragma once

// Finding a calibration board's corners in one grayscale image (OpenCV):
// checkerboards with findChessboardCornersSB (the whole board must be seen),
// ChArUco boards with ArUco marker detection and interpolateCornersCharuco
// (any part of the board with enough markers).

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "tools/mc-calibrate/board_file.h"

namespace mc {

// The corners found in one image: ids index Board::CornersInBoard().
struct BoardView {
  std::vector<int> corner_ids;
  std::vector<Eigen::Vector2d> pixels;  // OpenCV's convention, top-left pixel centre (0, 0)
};

class BoardDetector {
 public:
  explicit BoardDetector(const Board& board);
  ~BoardDetector();
  BoardDetector(const BoardDetector&) = delete;
  BoardDetector& operator=(const BoardDetector&) = delete;

  // Fills `view` and returns true when the board was found with at least
  // `min_corners` corners; otherwise says why in `why_not`.
  bool Detect(const cv::Mat& gray, int min_corners, BoardView* view, std::string* why_not) const;

  const Board& board() const { return board_; }

 private:
  struct Charuco;
  Board board_;
  std::unique_ptr<Charuco> charuco_;  // the OpenCV board and dictionary, charuco only
};

// An image of the board as printed, `pixels_per_square` per square, white
// margin `margin_squares` wide around it (for printing, and for tests).
cv::Mat DrawBoard(const Board& board, int pixels_per_square, double margin_squares);

}  // namespace mc
