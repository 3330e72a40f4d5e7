#include "tools/mc-report/index_page.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "core/util/options_check.h"
#include "mocap/version.h"
#include "tools/mc-report/html_page.h"

namespace mc {
namespace {

constexpr const char* kSummaryMeta = "<meta name=\"mc-report-summary\" content=\"";

std::string Unescape(std::string text) {
  const std::pair<const char*, const char*> entities[] = {
      {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&amp;", "&"}};
  for (const auto& [entity, plain] : entities) {
    for (size_t at = text.find(entity); at != std::string::npos; at = text.find(entity, at + 1)) {
      text.replace(at, std::string_view(entity).size(), plain);
    }
  }
  return text;
}

}  // namespace

void IndexOptions::Validate() const {
  if (report_paths.empty()) throw OptionsError("report_paths: give the report pages to list");
  if (output_path.empty()) throw OptionsError("output_path: give the index page to write (-o)");
  for (const std::string& path : report_paths) {
    if (path == output_path) {
      throw OptionsError("output_path '" + output_path +
                         "' is also a listed report; name another file");
    }
  }
}

std::map<std::string, std::string> ReadReportSummaryLine(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the report page", "check the path");
  // The line is in the page's head: the first few kB.
  std::string head(16384, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  const size_t begin = head.find(kSummaryMeta);
  const size_t end =
      begin == std::string::npos ? begin : head.find('"', begin + std::strlen(kSummaryMeta));
  if (end == std::string::npos) {
    throw InputError(path, "<head>",
                     "no <meta name=\"mc-report-summary\">: not a page written by mc-report",
                     "list the pages mc-report wrote (TRIAL.report.html)");
  }
  std::map<std::string, std::string> fields;
  std::stringstream pairs(Unescape(
      head.substr(begin + std::strlen(kSummaryMeta), end - begin - std::strlen(kSummaryMeta))));
  std::string pair;
  while (std::getline(pairs, pair, ';')) {
    const size_t equals = pair.find('=');
    if (equals != std::string::npos) fields[pair.substr(0, equals)] = pair.substr(equals + 1);
  }
  return fields;
}

int RunIndex(const IndexOptions& options) {
  options.Validate();
  const std::filesystem::path index_dir =
      std::filesystem::absolute(options.output_path).parent_path();
  const char* columns[][2] = {{"frames", "frames"},
                              {"duration_s", "duration (s)"},
                              {"cameras", "cameras"},
                              {"markers", "markers"},
                              {"measured_pct", "measured (%)"},
                              {"gaps", "gaps"},
                              {"ik_rms_median_mm", "IK RMS median (mm)"},
                              {"failed_poses", "failed poses"},
                              {"warnings", "warnings"},
                              {"not_drawn", "sections not drawn"}};
  std::string rows;
  for (const std::string& path : options.report_paths) {
    const std::map<std::string, std::string> fields = ReadReportSummaryLine(path);
    const std::string href =
        std::filesystem::relative(std::filesystem::absolute(path), index_dir).generic_string();
    const std::string trial = fields.contains("trial") ? fields.at("trial") : href;
    rows += "<tr><td><a href=\"" + HtmlEscape(href) + "\">" + HtmlEscape(trial) + "</a></td>";
    for (const auto& column : columns) {
      const auto found = fields.find(column[0]);
      rows += "<td>" +
              HtmlEscape(found == fields.end() || found->second.empty() ? "–" : found->second) +
              "</td>";
    }
    rows += "</tr>\n";
  }
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
      HtmlEscape(options.title) +
      " · mc-report</title>\n<style>body{font-family:\"DejaVu Sans\",sans-serif;font-size:14px;"
      "margin:16px;color:#1d2330}table{border-collapse:collapse}th,td{text-align:left;padding:4px "
      "12px 4px 0;border-bottom:1px solid #e4e6ea}td:not(:first-child){font-variant-numeric:"
      "tabular-nums}</style>\n</head>\n<body>\n<h1>" +
      HtmlEscape(options.title) + "</h1>\n<p>" + std::to_string(options.report_paths.size()) +
      " trial(s); each name opens its report (mc-report " + kVersion +
      ").</p>\n<table>\n<tr><th>trial</th>";
  for (const auto& column : columns) html += std::string("<th>") + column[1] + "</th>";
  html += "</tr>\n" + rows + "</table>\n</body>\n</html>\n";

  AtomicOutputFile output(options.output_path);
  {
    std::ofstream out(output.temp_path(), std::ios::binary);
    out << html;
    out.close();
    if (!out) {
      throw InputError(options.output_path, "", "cannot write the index",
                       "check that the directory exists, is writable and has space");
    }
  }
  output.Commit();
  return static_cast<int>(options.report_paths.size());
}

}  // namespace mc
