#pragma once

// The index of a session's reports: one line of figures per trial, linking
// its page (scripts/pipeline.mk makes it from the pages it wrote).

#include <map>
#include <string>
#include <vector>

namespace mc {

struct IndexOptions {
  std::vector<std::string> report_paths;  // pages written by mc-report
  std::string output_path;                // the index page
  std::string title = "Trials";

  // Throws OptionsError naming the flag and the rule it breaks.
  void Validate() const;
};

// The figures a report page carries in its <meta name="mc-report-summary">
// (key=value pairs; see RenderReportPage). Throws InputError naming the file
// when it has none (not a page of mc-report) or cannot be read.
std::map<std::string, std::string> ReadReportSummaryLine(const std::string& path);

// Writes the index atomically; returns the number of trials listed.
int RunIndex(const IndexOptions& options);

}  // namespace mc
