#pragma once

// Floor frame files (YAML, `format: mc.floor`, formats/SPEC.md): the markers of
// an L-frame, or 3-4 markers laid on the floor, at their positions in the world
// frame they define (z up). `mc-calibrate cameras --floor` finds them in a
// static trial and moves the calibration so that they sit there.
//
//   format: mc.floor
//   format_version: 1
//   markers:
//     - {name: origin, position: [0, 0, 0.007]}
//     - {name: x_axis, position: [0.6, 0, 0.007]}
//     - {name: y_axis, position: [0, 0.4, 0.007]}

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mc {

struct FloorMarker {
  std::string name;
  Eigen::Vector3d position_in_world = Eigen::Vector3d::Zero();  // m
};

struct FloorFrame {
  std::vector<FloorMarker> markers;  // 3 to 8, not collinear, distinct names
};

// Strict: fewer than 3 or more than 8 markers, duplicate names, markers closer
// than 2 cm, all markers (nearly) on one line, unknown keys, a wrong format or
// newer version throw InputError with the file and the line.
FloorFrame ReadFloorFile(const std::string& path);
FloorFrame ParseFloorYaml(const std::string& text, const std::string& source_name);
std::string FloorToYaml(const FloorFrame& floor);

}  // namespace mc
