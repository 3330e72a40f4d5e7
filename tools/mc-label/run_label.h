#pragma once

// mc-label's file-level driver around LabelPoints (pipeline/labeling/label.h).

#include <string>

#include "pipeline/labeling/label.h"
#include "pipeline/subject/subject_from_points.h"

namespace mc {

// --auto-calibrate: --model is a template; the subject is calibrated from
// the trial being labeled first (pipeline/subject/subject_from_points.h),
// then the trial is labeled with it.
struct AutoCalibrateOptions {
  bool enabled = false;
  std::string subject_output_path;        // --subject-out: the calibrated model YAML
  std::string report_path;                // --calibration-report: its JSON report
  double bvh_meters_per_unit = 0.056444;  // a BVH template's unit
  SubjectFromPointsOptions from_points;   // .label is set from LabelOptions
};

// Reads the files, labels, writes the labels file atomically with the model
// (and calibration) copied in. Throws InputError naming the file for bad
// input: not a points file, no calibration and no --up/--calib, a model with
// fewer than 3 markers, a trial where the subject never appears.
LabelSummary RunLabel(const LabelOptions& options, const AutoCalibrateOptions& auto_calibrate = {});

}  // namespace mc
