// mc-report: a trial's stage files -> one self-contained HTML report (summary,
// 3D viewer, plots) that opens from file:// in any browser, offline.

#include <cstdio>

#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "tools/mc-report/report.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Writes one self-contained HTML page about a trial from its stage files (any of "
      "*.frames.h5, *.c2d.h5, *.m3d.h5, *.labels.h5, *.pose.h5, one of each): a summary "
      "(frames, rate, cameras, markers, % labeled, gaps, worst markers, warnings, provenance), "
      "a 3D viewer (markers coloured by link, skeleton, unlabeled points, cameras, capture "
      "volume) and plots. Open it in any browser; it needs no server and no network.",
      "mc-report"};
  mc::CommonOptions common;
  mc::AddCommonOptions(app, &common);
  mc::ReportOptions options;
  app.add_option("inputs", options.input_paths, "Stage files of one trial")->required();
  app.add_option("-o,--output", options.output_path, "The HTML page to write")->required();
  return mc::RunTool(app, argc, argv, &common, [&] {
    const mc::ReportSummary summary = mc::RunReport(options);
    if (!common.quiet) std::fprintf(stderr, "%s\n", summary.Message(options.output_path).c_str());
  });
}
