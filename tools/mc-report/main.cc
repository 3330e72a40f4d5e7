// mc-report: a trial's stage files -> one self-contained HTML report (summary,
// 3D viewer, plots) that opens from file:// in any browser, offline; with
// --index, report pages -> an index page of one line per trial.

#include <cstdio>

#include "core/util/tool_main.h"
#include "tools/mc-report/index_page.h"
#include "tools/mc-report/report.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Writes one self-contained HTML page about a trial from its stage files (any of "
      "*.frames.h5, *.c2d.h5, *.m3d.h5, *.labels.h5, *.pose.h5, one of each): a summary "
      "(frames, rate, cameras, markers, % labeled, gaps, worst markers, warnings, provenance), "
      "a 3D viewer (markers coloured by link, skeleton, unlabeled points, cameras, capture "
      "volume) and plots. Open it in any browser; it needs no server and no network. With "
      "--index the inputs are report pages, and the output lists them, one line of figures each.",
      "mc-report"};
  mc::CommonOptions common;
  mc::AddCommonOptions(app, &common);
  std::vector<std::string> inputs;
  std::string output;
  bool index = false;
  mc::IndexOptions index_options;
  app.add_option("inputs", inputs, "Stage files of one trial (with --index: report pages)")
      ->required();
  app.add_option("-o,--output", output, "The HTML page to write")->required();
  std::string calibration_report;
  app.add_option("--calibration-report", calibration_report,
                 "A calibration report (mc-calibrate cameras --report) for the camera figures");
  app.add_flag("--index", index, "Write an index page of the given report pages");
  app.add_option("--title", index_options.title, "The index page's title")->capture_default_str();
  return mc::RunTool(app, argc, argv, &common, [&] {
    if (index) {
      index_options.report_paths = inputs;
      index_options.output_path = output;
      const int count = mc::RunIndex(index_options);
      if (!common.quiet)
        std::fprintf(stderr, "mc-report: %d reports -> %s\n", count, output.c_str());
      return;
    }
    mc::ReportOptions options;
    options.input_paths = inputs;
    options.output_path = output;
    options.calibration_report_path = calibration_report;
    const mc::ReportSummary summary = mc::RunReport(options);
    if (!common.quiet) std::fprintf(stderr, "%s\n", summary.Report().c_str());
  });
}
