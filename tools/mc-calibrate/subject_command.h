#pragma once

#include <string>
#include <vector>

#include "pipeline/subject/subject_calibration.h"
#include "pipeline/subject/subject_from_points.h"
#include "tools/mc-calibrate/subcommand.h"

namespace mc {

// `mc-calibrate subject`: fits a template model's marker offsets and segment
// lengths to a subject's labeled trials (issue 8; see README.md here).
Subcommand AddSubjectCommand(CLI::App& parent, const CalibrateContext* context);

// What the command line gives, for running the command in-process (tests).
struct CalibrateSubjectOptions {
  std::string template_path;  // mc.model YAML or BVH
  std::string markers_path;   // mc.markerset (offsets optional); empty: the template's markers
  std::vector<std::string> trial_paths;  // *.labels.h5
  // Unlabeled trials (*.m3d.h5): labels and subject found together
  // (pipeline/subject/subject_from_points.h).
  std::vector<std::string> points_paths;
  std::vector<std::string> labels_out_paths;  // per points trial, its final labels
  std::string up_axis;                        // --up, for points files without a calibration
  std::string calibration_path;               // --calib
  std::string output_path;                    // the calibrated mc.model YAML
  std::string report_path;                    // optional JSON report
  std::string model_name;                     // of the output; empty: "<template>_calibrated"
  double bvh_meters_per_unit = 0.056444;      // CMU's unit
  std::string command_line;                   // for the output's header
  SubjectCalibrationOptions calibration;
  SubjectFromPointsOptions from_points;  // its .calibration is `calibration`
  // Labeled trials only: write the clusters of unlabeled points that move
  // with a link into the model as decoys (pipeline/subject FindDecoys).
  bool find_decoys = true;
  int threads = 0;  // for the decoy search; 0: all cores
};

// Reads the template and trials, calibrates (from points: labels too),
// writes the model (and report, and labels) atomically; returns the
// calibration's summary. Throws InputError / UsageError.
SubjectCalibrationSummary RunCalibrateSubject(const CalibrateSubjectOptions& options);

}  // namespace mc
