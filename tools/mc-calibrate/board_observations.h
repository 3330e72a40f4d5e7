#pragma once

// Board corner observations from several cameras at once: caliscope's
// `xy_CHARUCO.csv` (per camera and sync index, each ChArUco corner's pixel and
// its position on the board) and `xyz_CHARUCO.csv` (the corners caliscope
// triangulated, world frame, m), as the board bundle adjustment takes them.

#include <Eigen/Core>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace mc {

struct BoardObservation {
  int sync_index = 0;  // the moment (one board pose)
  int camera = 0;      // caliscope's cam_id / port
  int corner = 0;      // keypoint id on the board
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  Eigen::Vector3d corner_in_board = Eigen::Vector3d::Zero();  // m, z = 0
};

// (sync index, corner id) -> position in the world (m).
using TriangulatedCorners = std::map<std::pair<int, int>, Eigen::Vector3d>;

// Strict readers: a missing column, a value that is not a number, a non-finite
// number or a duplicate throw InputError naming the file and the line.
std::vector<BoardObservation> ReadCaliscopeCornerObservations(const std::string& path);
TriangulatedCorners ReadCaliscopeTriangulatedCorners(const std::string& path);

}  // namespace mc
