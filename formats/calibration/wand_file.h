#pragma once

// Calibration wand files (YAML, `format: mc.wand`, formats/SPEC.md): two or
// three markers on a straight rod, at known distances along it. With three,
// the middle marker must sit off the rod's midpoint, so that each camera can
// tell the two ends apart from its 2D image alone. A two-marker wand (only its
// length is known) cannot be told from other pairs of blobs or end from end in
// one image: mc-calibrate then needs camera-frames with exactly two blobs and
// matches the ends between cameras by epipolar geometry.
//
//   format: mc.wand
//   format_version: 1
//   markers:                # metres along the rod from the first marker
//     - {name: end_a, position: 0}
//     - {name: middle, position: 0.2}
//     - {name: end_b, position: 0.5}
//   marker_diameter: 0.014  # optional, metres

#include <array>
#include <string>

namespace mc {

struct Wand {
  int marker_count = 3;  // 2 or 3; the arrays' first marker_count entries are used
  std::array<std::string, 3> marker_names = {"end_a", "middle", "end_b"};
  // Positions along the rod, strictly increasing, the first 0.
  std::array<double, 3> marker_position_m = {0.0, 0.2, 0.5};
  double marker_diameter_m = 0.014;

  // A two-marker wand of this length (m).
  static Wand TwoMarker(double length_m);
  int last_marker() const { return marker_count - 1; }
  double length_m() const { return marker_position_m[last_marker()] - marker_position_m[0]; }
  // Three markers: (middle - first) / (last - middle), the ratio the detector
  // looks for.
  double distance_ratio() const {
    return (marker_position_m[1] - marker_position_m[0]) /
           (marker_position_m[2] - marker_position_m[1]);
  }
};

// Reading is strict: not two or three markers, positions not strictly
// increasing, a middle marker within 10 % of the rod's midpoint (ends not
// distinguishable), unknown keys, a wrong format or newer version throw
// InputError with the file and the line.
Wand ReadWandFile(const std::string& path);
Wand ParseWandYaml(const std::string& text, const std::string& source_name);
std::string WandToYaml(const Wand& wand);

}  // namespace mc
