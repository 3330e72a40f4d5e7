#pragma once

// Images of a calibration board seen through a known camera, lens distortion
// included: what `mc-calibrate intrinsics` is tested on (a virtual studio for
// intrinsics, like mc-synth is for the rest), and a way to check a board file
// against a real camera before printing.
//
// Each output pixel is the mean of supersampling^2 samples; a sample's ray
// (the camera model inverted, core/geometry Undistort) meets the board's plane
// and reads the printed board (DrawBoard) bilinearly: anti-aliased edges whose
// corners sit where the camera model puts them.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "tools/mc-calibrate/board_file.h"

namespace mc {

struct BoardRenderingOptions {
  int supersampling = 3;
  int pixels_per_square = 64;                        // of the printed board image
  double margin_squares = 0.5;                       // white border around the board
  double black = 30, white = 220, background = 110;  // grey levels
  double noise_sd = 2.0;                             // Gaussian noise per pixel, grey levels
};

class BoardRenderer {
 public:
  // Precomputes every sample's ray through `intrinsics`; an image is width x height.
  BoardRenderer(const Board& board, const CameraIntrinsics& intrinsics, int width, int height,
                const BoardRenderingOptions& options = {});

  // An 8-bit grayscale image of the board at `camera_from_board` (board frame
  // of Board::CornersInBoard), noise seeded by `seed`.
  cv::Mat Render(const Rigid3d& camera_from_board, uint64_t seed) const;

 private:
  Board board_;
  int width_, height_;
  BoardRenderingOptions options_;
  cv::Mat printed_;                    // the board as printed, grey levels (float)
  std::vector<Eigen::Vector2f> rays_;  // normalized (x/z, y/z) per sample; NaN: none
  double board_origin_in_printed_px_;  // where board-frame (0, 0) lies in printed_
  double printed_px_per_m_;
};

}  // namespace mc
