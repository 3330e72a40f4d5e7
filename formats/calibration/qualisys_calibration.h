#pragma once

// Importing a Qualisys Track Manager calibration export (`.qca.txt`, XML):
//
//   <calibration ...><cameras>
//     <camera active="1" serial="..." viewrotation="0" ...>
//       <fov_marker left top right bottom/>     the marker image, sensor pixels
//       <transform x y z r11 ... r33/>          position (mm), rotation
//       <intrinsic focalLengthU focalLengthV centerPointU centerPointV
//                  radialDistortion1..3 tangentalDistortion1..2 skew .../>
//     </camera> ...
//
// Conventions (checked against Pose2Sim's own conversion of the same file,
// ../shared/data/calibration/pose2sim-qualisys, to ~1e-15):
//   - camera_from_world rotation = diag(1, -1, -1) * R, with R the matrix
//     [[r11 r12 r13] [r21 r22 r23] [r31 r32 r33]]: Qualisys' camera axes are
//     x right, y up, z backwards; ours (OpenCV's) are x right, y down, z forwards.
//   - the camera centre in the world is (x, y, z) / 1000 (mm -> m).
//   - focalLength*, centerPoint* are in 1/64 sensor pixels: divided by 64; the
//     principal point is then taken relative to fov_marker's left/top corner.
//   - the image size is fov_marker's (right - left + 1) x (bottom - top + 1).
//   - the distortion coefficients are divided by 64 as well, as Pose2Sim does
//     (the README discusses why that is doubtful; `raw_distortion` keeps them).
// Cameras with active="0" are left out. A non-zero skew or viewrotation, a
// missing element or attribute, a number that does not parse, or a rotation
// that is not one is an InputError naming the file, the line, the camera and
// the element.

#include <string>

#include "formats/calibration/calibration_file.h"

namespace mc {

struct QualisysImportOptions {
  // Keep radialDistortion*/tangentalDistortion* as they are instead of / 64.
  bool raw_distortion = false;
};

Calibration ReadQualisysCalibrationFile(const std::string& path,
                                        const QualisysImportOptions& options = {});
Calibration ParseQualisysCalibration(const std::string& text, const std::string& source_name,
                                     const QualisysImportOptions& options = {});

// Whether `text` looks like XML (its first non-blank character is '<'): how
// `mc-calibrate import` tells a Qualisys export from a TOML file.
bool LooksLikeXml(const std::string& text);

}  // namespace mc
