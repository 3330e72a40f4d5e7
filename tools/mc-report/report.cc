#include "tools/mc-report/report.h"

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "core/util/options_check.h"
#include "tools/mc-report/blob_writer.h"
#include "tools/mc-report/html_page.h"
#include "tools/mc-report/trial_figures.h"
#include "tools/mc-report/trial_inputs.h"
#include "tools/mc-report/viewer_data.h"
#include "tools/mc-report/web_bundle.h"

namespace mc {

void ReportOptions::Validate() const {
  if (input_paths.empty()) {
    throw OptionsError("input_paths: give at least one stage file of the trial (*.pose.h5, ...)");
  }
  if (output_path.empty())
    throw OptionsError("output_path: give the page to write (-o report.html)");
  if (output_path == "-")
    throw OptionsError("output_path: the report is a file; '-' is not supported");
  for (const std::string& path : input_paths) {
    if (path == "-") throw OptionsError("input_paths: the report reads files, not stdin ('-')");
    if (path == output_path) {
      throw OptionsError("output_path '" + output_path + "' is also an input; name another file");
    }
  }
}

std::string ReportSummary::Report() const {
  char text[512];
  std::snprintf(text, sizeof(text),
                "mc-report: %s: %lld frames, %d markers, %d cameras, %.1f %% labeled -> %s "
                "(%.1f MB; data %.1f MB deflated to %.1f MB)",
                trial_name.c_str(), static_cast<long long>(num_frames), num_markers, num_cameras,
                100 * measured_fraction, output_path.c_str(), page_bytes / 1e6, data_bytes / 1e6,
                compressed_data_bytes / 1e6);
  std::string message = text;
  for (const std::string& m : missing) message += "\n  not drawn: " + m;
  return message;
}

ReportSummary RunReport(const ReportOptions& options) {
  options.Validate();
  const TrialInputs inputs = ReadTrialInputs(options.input_paths);
  TrialFigures figures = ComputeTrialFigures(inputs);
  if (!options.calibration_report_path.empty()) {
    figures.calibration_report = ReadCalibrationReportFile(options.calibration_report_path);
    for (const std::string& w : figures.calibration_report->warnings) {
      figures.warnings.push_back("calibration report: " + w);
    }
    for (const CalibrationReportCamera& camera : figures.calibration_report->cameras) {
      if (std::find(figures.camera_ids.begin(), figures.camera_ids.end(), camera.id) ==
          figures.camera_ids.end()) {
        figures.warnings.push_back("the calibration report " + options.calibration_report_path +
                                   " names camera " + camera.id +
                                   ", which the trial does not have");
      }
    }
  }
  BlobWriter blob;
  const std::string data_json = BuildViewerData(inputs, figures, &blob);
  const std::string compressed = ZlibCompress(blob.bytes());
  const std::string page =
      RenderReportPage(inputs, figures, data_json, Base64Encode(compressed), ReportPageScript());

  AtomicOutputFile output(options.output_path);
  {
    std::ofstream out(output.temp_path(), std::ios::binary);
    out.write(page.data(), static_cast<std::streamsize>(page.size()));
    out.close();
    if (!out) {
      throw InputError(options.output_path, "", "cannot write the report",
                       "check that the directory exists, is writable and has space");
    }
  }
  output.Commit();

  ReportSummary summary;
  summary.trial_name = inputs.trial_name;
  summary.output_path = options.output_path;
  summary.num_frames = figures.num_frames;
  summary.num_markers = inputs.labels ? inputs.labels->num_markers() : 0;
  summary.num_cameras = figures.num_cameras;
  summary.measured_fraction = figures.measured_fraction;
  summary.page_bytes = static_cast<int64_t>(page.size());
  summary.data_bytes = static_cast<int64_t>(blob.bytes().size());
  summary.compressed_data_bytes = static_cast<int64_t>(compressed.size());
  for (const auto& [section, why] : figures.missing)
    summary.missing.push_back(section + ": " + why);
  summary.warnings = figures.warnings;
  return summary;
}

}  // namespace mc
