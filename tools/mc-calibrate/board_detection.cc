#include "tools/mc-calibrate/board_detection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/error.h"

namespace mc {

struct BoardDetector::Charuco {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::CharucoBoard> board;
  cv::Ptr<cv::aruco::DetectorParameters> parameters;
};

namespace {

cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const Board& board,
                                                  cv::Ptr<cv::aruco::Dictionary>* dictionary) {
  *dictionary = cv::aruco::getPredefinedDictionary(board.dictionary_id);
  return cv::aruco::CharucoBoard::create(board.columns, board.rows,
                                         static_cast<float>(board.square_size_m),
                                         static_cast<float>(board.marker_size_m), *dictionary);
}

}  // namespace

BoardDetector::BoardDetector(const Board& board) : board_(board) {
  if (board.type != BoardType::kCharuco) return;
  MC_CHECK(board.dictionary_id >= 0) << "charuco board without a dictionary";
  charuco_ = std::make_unique<Charuco>();
  charuco_->board = MakeCharucoBoard(board, &charuco_->dictionary);
  charuco_->parameters = cv::aruco::DetectorParameters::create();
  // Subpixel marker corners, in a small window: the default (5) reaches the
  // chessboard corner beside each marker corner in small images and snaps to it.
  charuco_->parameters->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  charuco_->parameters->cornerRefinementWinSize = 2;
  // Our corner ids must be OpenCV's.
  const std::vector<Eigen::Vector3d> corners = board.CornersInBoard();
  MC_CHECK(corners.size() == charuco_->board->chessboardCorners.size());
  for (size_t i = 0; i < corners.size(); ++i) {
    const cv::Point3f& c = charuco_->board->chessboardCorners[i];
    MC_CHECK((corners[i] - Eigen::Vector3d(c.x, c.y, c.z)).norm() < 1e-6) << "corner " << i;
  }
}

BoardDetector::~BoardDetector() = default;

bool BoardDetector::Detect(const cv::Mat& gray, int min_corners, BoardView* view,
                           std::string* why_not) const {
  view->corner_ids.clear();
  view->pixels.clear();
  if (!charuco_) {
    std::vector<cv::Point2f> corners;
    const cv::Size pattern(board_.columns, board_.rows);
    const bool found = cv::findChessboardCornersSB(
        gray, pattern, corners, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY);
    if (!found || static_cast<int>(corners.size()) != board_.NumCorners()) {
      *why_not = "checkerboard not found (all " + std::to_string(board_.columns) + " x " +
                 std::to_string(board_.rows) + " inner corners must be visible)";
      return false;
    }
    for (size_t i = 0; i < corners.size(); ++i) {
      view->corner_ids.push_back(static_cast<int>(i));
      view->pixels.emplace_back(corners[i].x, corners[i].y);
    }
    return true;
  }
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(gray, charuco_->dictionary, marker_corners, marker_ids,
                           charuco_->parameters, rejected);
  if (marker_ids.empty()) {
    *why_not = "no ArUco marker of " + board_.dictionary + " found";
    return false;
  }
  // OpenCV 4.6 names the corners that two detected markers flank, but its
  // subpixel positions are 0.5 px off (opencv_contrib #3024, fixed upstream in
  // opencv #28380) and sometimes snap to a marker's corner (#3301). So each
  // corner is placed again here: predicted by the homographies of its flanking
  // markers, refined by cornerSubPix in a window that stays clear of them, and
  // dropped if the refinement wandered off the prediction.
  std::vector<cv::Point2f> interpolated;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, charuco_->board,
                                       interpolated, ids, cv::noArray(), cv::noArray(), 2);
  const cv::aruco::CharucoBoard& cv_board = *charuco_->board;
  const double flank = 1.5 * std::sqrt(2.0) * (board_.square_size_m - board_.marker_size_m) / 2;
  int dropped = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    const cv::Point3f& c3 = cv_board.chessboardCorners[ids[i]];
    const cv::Point2f corner(c3.x, c3.y);
    cv::Point2d predicted(0, 0);
    double clearance_px = std::numeric_limits<double>::infinity();
    int flanking = 0;
    for (size_t m = 0; m < marker_ids.size(); ++m) {
      const auto it = std::find(cv_board.ids.begin(), cv_board.ids.end(), marker_ids[m]);
      if (it == cv_board.ids.end()) continue;
      const std::vector<cv::Point3f>& object = cv_board.objPoints[it - cv_board.ids.begin()];
      int nearest = -1;
      double nearest_m = flank;
      for (int j = 0; j < 4; ++j) {
        const double dist = std::hypot(object[j].x - corner.x, object[j].y - corner.y);
        if (dist < nearest_m) nearest_m = dist, nearest = j;
      }
      if (nearest < 0) continue;
      std::vector<cv::Point2f> from(4);
      for (int j = 0; j < 4; ++j) from[j] = cv::Point2f(object[j].x, object[j].y);
      const cv::Mat h = cv::getPerspectiveTransform(from, marker_corners[m]);
      std::vector<cv::Point2f> mapped;
      cv::perspectiveTransform(std::vector<cv::Point2f>{corner, from[nearest]}, mapped, h);
      predicted += cv::Point2d(mapped[0]);
      clearance_px = std::min(clearance_px, cv::norm(mapped[1] - mapped[0]));
      ++flanking;
    }
    if (flanking == 0) {
      ++dropped;
      continue;
    }
    predicted *= 1.0 / flanking;
    // The marker's corner sits diagonally at clearance_px: keep the window inside.
    const int half = std::clamp(static_cast<int>(clearance_px / std::sqrt(2.0) - 1.5), 2, 12);
    std::vector<cv::Point2f> refined = {cv::Point2f(predicted)};
    cv::cornerSubPix(gray, refined, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-3));
    if (cv::norm(cv::Point2d(refined[0]) - predicted) > std::min(0.5 * clearance_px, half * 1.0)) {
      ++dropped;
      continue;
    }
    view->corner_ids.push_back(ids[i]);
    view->pixels.emplace_back(refined[0].x, refined[0].y);
  }
  if (static_cast<int>(view->corner_ids.size()) < min_corners) {
    *why_not = std::to_string(marker_ids.size()) + " markers but only " +
               std::to_string(view->corner_ids.size()) + " ChArUco corners (" +
               std::to_string(dropped) + " dropped as misplaced; at least " +
               std::to_string(min_corners) + " needed)";
    view->corner_ids.clear();
    view->pixels.clear();
    return false;
  }
  return true;
}

cv::Mat DrawBoard(const Board& board, int pixels_per_square, double margin_squares) {
  const int margin = static_cast<int>(std::lround(margin_squares * pixels_per_square));
  const int squares_x = board.type == BoardType::kCharuco ? board.columns : board.columns + 1;
  const int squares_y = board.type == BoardType::kCharuco ? board.rows : board.rows + 1;
  cv::Mat image(squares_y * pixels_per_square + 2 * margin,
                squares_x * pixels_per_square + 2 * margin, CV_8UC1, cv::Scalar(255));
  if (board.type == BoardType::kCharuco) {
    cv::Ptr<cv::aruco::Dictionary> dictionary;
    cv::Ptr<cv::aruco::CharucoBoard> charuco = MakeCharucoBoard(board, &dictionary);
    cv::Mat inner;
    charuco->draw(cv::Size(squares_x * pixels_per_square, squares_y * pixels_per_square), inner, 0,
                  1);
    inner.copyTo(image(cv::Rect(margin, margin, inner.cols, inner.rows)));
    return image;
  }
  // The top-left square is black, so that corner (0, 0) is the first inner one.
  for (int y = 0; y < squares_y; ++y) {
    for (int x = 0; x < squares_x; ++x) {
      if ((x + y) % 2 != 0) continue;
      cv::rectangle(image,
                    cv::Rect(margin + x * pixels_per_square, margin + y * pixels_per_square,
                             pixels_per_square, pixels_per_square),
                    cv::Scalar(0), cv::FILLED);
    }
  }
  return image;
}

}  // namespace mc
