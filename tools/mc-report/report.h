#pragma once

// mc-report: one self-contained HTML page about a trial, from its stage
// files: the summary a user checks before trusting it, a 3D viewer (markers,
// skeleton, points, cameras) and plots.

#include <string>
#include <vector>

namespace mc {

struct ReportOptions {
  std::vector<std::string> input_paths;  // stage files of one trial, any kinds, one of each
  std::string output_path;               // the HTML page
  // Optional: a calibration report (mc-calibrate cameras --report) whose
  // per-camera figures join the camera table and get a plot.
  std::string calibration_report_path;

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

struct ReportSummary {
  std::string trial_name;
  std::string output_path;  // the page written
  int64_t num_frames = 0;
  int num_markers = 0;
  int num_cameras = 0;
  double measured_fraction = 0;       // of marker-frames
  int64_t page_bytes = 0;             // the HTML file
  int64_t data_bytes = 0;             // the embedded binary data, before compression
  int64_t compressed_data_bytes = 0;  // ... deflated
  std::vector<std::string> missing;   // "section: why", sections not drawn
  std::vector<std::string> warnings;  // the summary's warnings

  // A line for stderr: what was written.
  std::string Report() const;
};

// Reads the inputs, writes the page atomically (nothing under output_path on
// failure). Throws InputError (bad or mismatched inputs) or UsageError.
ReportSummary RunReport(const ReportOptions& options);

}  // namespace mc
