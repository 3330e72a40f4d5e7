#pragma once

#include <string>
#include <vector>

#include "pipeline/subject/subject_calibration.h"
#include "tools/mc-calibrate/subcommand.h"

namespace mc {

// `mc-calibrate subject`: fits a template model's marker offsets and segment
// lengths to a subject's labeled trials (issue 8; see README.md here).
Subcommand AddSubjectCommand(CLI::App& parent, const CalibrateContext* context);

// What the command line gives, for running the command in-process (tests).
struct SubjectCommandOptions {
  std::string template_path;  // mc.model YAML or BVH
  std::string markers_path;   // mc.markerset (offsets optional); empty: the template's markers
  std::vector<std::string> trial_paths;   // *.labels.h5
  std::string output_path;                // the calibrated mc.model YAML
  std::string report_path;                // optional JSON report
  std::string model_name;                 // of the output; empty: "<template>_calibrated"
  double bvh_meters_per_unit = 0.056444;  // CMU's unit
  std::string command_line;               // for the output's header
  SubjectCalibrationOptions calibration;
};

// Reads the template and trials, calibrates, writes the model (and report)
// atomically; returns the summary. Throws InputError / UsageError.
SubjectCalibrationSummary RunCalibrateSubject(const SubjectCommandOptions& options);

}  // namespace mc
