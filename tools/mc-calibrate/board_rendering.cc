#include "tools/mc-calibrate/board_rendering.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

#include "tools/mc-calibrate/board_detection.h"

namespace mc {

BoardRenderer::BoardRenderer(const Board& board, const CameraIntrinsics& intrinsics, int width,
                             int height, const BoardRenderingOptions& options)
    : board_(board), width_(width), height_(height), options_(options) {
  cv::Mat printed = DrawBoard(board, options.pixels_per_square, options.margin_squares);
  // Grey levels as the camera sees the print.
  printed.convertTo(printed_, CV_32F, (options.white - options.black) / 255.0, options.black);
  printed_px_per_m_ = options.pixels_per_square / board.square_size_m;
  // Board-frame (0, 0): the first inner corner of a checkerboard is one square
  // in from the printed squares' edge, a ChArUco board's origin is that edge.
  const double origin_squares =
      options.margin_squares + (board.type == BoardType::kCheckerboard ? 1.0 : 0.0);
  board_origin_in_printed_px_ = origin_squares * options.pixels_per_square;

  const int s = options.supersampling;
  rays_.resize(static_cast<size_t>(width) * s * height * s);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < height * s; ++y) {
    for (int x = 0; x < width * s; ++x) {
      // The sample's position in output pixels (centre of pixel 0 at 0).
      const Eigen::Vector2d pixel((x + 0.5) / s - 0.5, (y + 0.5) / s - 0.5);
      const Eigen::Vector2d distorted((pixel.x() - intrinsics.cx) / intrinsics.fx,
                                      (pixel.y() - intrinsics.cy) / intrinsics.fy);
      Eigen::Vector2d normalized;
      rays_[static_cast<size_t>(y) * width * s + x] = Undistort(intrinsics, distorted, &normalized)
                                                          ? normalized.cast<float>()
                                                          : Eigen::Vector2f(nan, nan);
    }
  }
}

cv::Mat BoardRenderer::Render(const Rigid3d& camera_from_board, uint64_t seed) const {
  const int s = options_.supersampling;
  // Plain arithmetic in the per-sample loop: it runs millions of times per
  // image, also in the unoptimized sanitizer build.
  const Eigen::Matrix3d r = camera_from_board.RotationMatrix();
  const Eigen::Vector3d t = camera_from_board.translation;
  const double n0 = r(0, 2), n1 = r(1, 2), n2 = r(2, 2);  // the board's z axis in the camera
  const double plane = n0 * t.x() + n1 * t.y() + n2 * t.z();
  const double scale = printed_px_per_m_;
  const double offset = board_origin_in_printed_px_ - 0.5;  // printed pixel centres at integers
  cv::Mat map_x(height_ * s, width_ * s, CV_32F), map_y(height_ * s, width_ * s, CV_32F);
  for (int y = 0; y < height_ * s; ++y) {
    float* mx = map_x.ptr<float>(y);
    float* my = map_y.ptr<float>(y);
    const Eigen::Vector2f* rays = &rays_[static_cast<size_t>(y) * width_ * s];
    for (int x = 0; x < width_ * s; ++x) {
      mx[x] = my[x] = -1e6f;  // outside the printed board: background
      const double dx = rays[x].x(), dy = rays[x].y();
      if (!std::isfinite(dx)) continue;
      const double denominator = n0 * dx + n1 * dy + n2;
      if (std::abs(denominator) < 1e-12) continue;
      const double depth = plane / denominator;
      if (depth <= 0) continue;
      const double px = depth * dx - t.x(), py = depth * dy - t.y(), pz = depth - t.z();
      // on_board = r^T (point - t); only its x and y.
      const double bx = r(0, 0) * px + r(1, 0) * py + r(2, 0) * pz;
      const double by = r(0, 1) * px + r(1, 1) * py + r(2, 1) * pz;
      mx[x] = static_cast<float>(offset + bx * scale);
      my[x] = static_cast<float>(offset + by * scale);
    }
  }
  cv::Mat sampled;
  cv::remap(printed_, sampled, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(options_.background));
  cv::Mat image;
  cv::resize(sampled, image, cv::Size(width_, height_), 0, 0, cv::INTER_AREA);
  std::mt19937_64 random(seed);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(options_.noise_sd));
  cv::Mat out(height_, width_, CV_8UC1);
  for (int y = 0; y < height_; ++y) {
    const float* in = image.ptr<float>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < width_; ++x) {
      o[x] = cv::saturate_cast<uint8_t>(in[x] + (options_.noise_sd > 0 ? noise(random) : 0.0f));
    }
  }
  return out;
}

}  // namespace mc
