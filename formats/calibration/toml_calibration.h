#pragma once

// Importing camera calibrations in the OpenCV/anipose/Pose2Sim TOML convention
// (one table per camera: size, matrix (K), distortions (k1 k2 p1 p2 [k3]),
// rotation (a Rodrigues vector or a 3x3 matrix) and translation of
// camera_from_world, metres), as Pose2Sim writes them ([cam_01] tables with a
// name) and as caliscope writes them ([cameras.N] tables with a cam_id).
// Tables without a `matrix` ([metadata], ...) are skipped. Fisheye cameras are
// refused (our camera model is OpenCV's pinhole one).
//
// Only the TOML the two writers use is read: tables, `key = value` with
// numbers, strings, booleans and (nested, multi-line) arrays, and comments;
// anything else is an InputError naming the line.

#include <string>

#include "formats/calibration/calibration_file.h"

namespace mc {

Calibration ReadTomlCalibrationFile(const std::string& path);
Calibration ParseTomlCalibration(const std::string& text, const std::string& source_name);

}  // namespace mc
