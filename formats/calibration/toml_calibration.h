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

// Writing in Pose2Sim's layout: one [table] per camera (the id, with
// characters other than letters, digits, '_' and '-' replaced by '_'; `name`
// keeps the id), size, matrix, distortions (4 values, 5 when k3 != 0),
// Rodrigues rotation and translation of camera_from_world (m), fisheye =
// false; numbers with 17 significant digits, so ParseTomlCalibration gives the
// cameras back to ~1e-15. Up axis, frame rate and volume have no place there.
std::string CalibrationToToml(const Calibration& calibration);
// Atomically: the file appears only when complete.
void WriteTomlCalibrationFile(const std::string& path, const Calibration& calibration);

}  // namespace mc
