#include "tools/mc-report/html_page.h"

#include "core/util/markup_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "mocap/version.h"

namespace mc {
namespace {

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

std::string Row(std::string_view name, std::string_view value_html) {
  return "<tr><th>" + HtmlEscape(name) + "</th><td>" + std::string(value_html) + "</td></tr>\n";
}

// Median and max of the finite values, or "".
std::string MedianMax(const std::vector<float>& values, const char* unit) {
  std::vector<float> finite;
  for (float v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  if (finite.empty()) return "";
  std::sort(finite.begin(), finite.end());
  return Format("median %.2f ", finite[finite.size() / 2]) + unit +
         Format(", max %.2f ", finite.back()) + unit;
}

double Mean(const std::vector<int>& values) {
  if (values.empty()) return 0;
  return std::accumulate(values.begin(), values.end(), 0.0) / values.size();
}

std::string SummaryTable(const TrialInputs& inputs, const TrialFigures& f) {
  std::string rows;
  const auto& frames = inputs.trial.frame_index;
  rows += Row("Trial", HtmlEscape(inputs.trial_name));
  rows +=
      Row("Frames",
          std::to_string(f.num_frames) +
              (frames.empty() ? ""
                              : " (numbers " + std::to_string(frames.front()) + "–" +
                                    std::to_string(frames.back()) + ")") +
              (f.dropped_frames > 0 ? ", " + std::to_string(f.dropped_frames) + " dropped" : ""));
  rows += Row("Rate", Format("%g Hz", f.frame_rate_hz));
  rows += Row("Duration", Format("%.2f s", f.num_frames / f.frame_rate_hz));
  rows += Row("Cameras",
              f.num_cameras > 0
                  ? std::to_string(f.num_cameras)
                  : "<span class=\"missing\">unknown (no calibration, centroids or points)</span>");
  if (inputs.labels) {
    rows += Row("Markers", std::to_string(inputs.labels->num_markers()));
    rows += Row("Labeled", Format("%.1f %% of marker-frames measured", 100 * f.measured_fraction) +
                               Format(", %.1f %% gap-filled", 100 * f.predicted_fraction));
    int64_t longest = 0;
    for (const MarkerFigures& m : f.markers) longest = std::max(longest, m.longest_gap);
    rows += Row("Gaps", std::to_string(f.gaps) + " (longest " + std::to_string(longest) +
                            " frames, " + Format("%.2f s)", longest / f.frame_rate_hz));
    std::string worst;
    for (int i : f.worst_markers) {
      const MarkerFigures& m = f.markers[i];
      if (!worst.empty()) worst += ", ";
      worst += HtmlEscape(m.name) +
               Format(" %.1f %%", 100.0 * m.measured / std::max<int64_t>(1, f.num_frames));
    }
    rows += Row("Worst markers", worst.empty() ? "none: every marker measured in every frame"
                                               : worst + " (measured)");
  } else {
    rows += Row("Markers", "<span class=\"missing\">no labels file</span>");
  }
  if (!f.num_points.empty())
    rows += Row("Points per frame", Format("%.1f (mean)", Mean(f.num_points)));
  if (!f.num_unlabeled.empty()) {
    rows += Row("Unlabeled points per frame", Format("%.1f (mean)", Mean(f.num_unlabeled)));
  }
  if (!f.label_residual_mm.empty())
    rows += Row("Labeling residual", MedianMax(f.label_residual_mm, "mm"));
  if (inputs.pose) {
    rows += Row("IK residual (RMS per frame)", MedianMax(f.ik_rms_mm, "mm"));
    rows += Row("Failed poses", std::to_string(f.failed_poses));
  }
  if (!f.point_residual_px.empty()) {
    rows += Row("Point reprojection (median per frame)", MedianMax(f.point_residual_px, "px"));
  }
  std::string html = "<table class=\"summary\">\n" + rows + "</table>\n";
  html += "<h3>Warnings</h3>\n";
  if (f.warnings.empty()) {
    html += "<p class=\"ok\">none</p>\n";
  } else {
    html += "<ul class=\"warnings\">\n";
    for (const std::string& w : f.warnings) html += "<li>" + HtmlEscape(w) + "</li>\n";
    html += "</ul>\n";
  }
  return html;
}

std::string FilesTable(const TrialInputs& inputs) {
  std::string html =
      "<table class=\"files\"><tr><th>file</th><th>kind</th><th>written by</th><th>at</th>"
      "<th>command line and history</th></tr>\n";
  for (const InputFile& file : inputs.files) {
    const Provenance& p = file.provenance;
    std::string history;
    for (const std::string& step : p.history) history += "<li>" + HtmlEscape(step) + "</li>";
    html += "<tr><td>" + HtmlEscape(file.path) + "</td><td>" + HtmlEscape(DescribeKind(file.kind)) +
            "</td><td>" + HtmlEscape(p.creator + " " + p.creator_version) + "</td><td>" +
            HtmlEscape(p.created_utc) + "</td><td><code>" + HtmlEscape(p.command_line) + "</code>" +
            (history.empty() ? ""
                             : "<details><summary>" + std::to_string(p.history.size()) +
                                   " earlier steps</summary><ol>" + history + "</ol></details>") +
            "</td></tr>\n";
  }
  return html + "</table>\n";
}

std::string CamerasTable(const TrialFigures& f) {
  if (f.num_cameras == 0) return "";
  std::string html =
      "<table class=\"cameras\"><tr><th>camera</th><th>image (px)</th><th>focal (px)</th>"
      "<th>position (m)</th><th>reprojection RMS (px)</th><th>rays</th><th>frames missing</th>";
  if (f.calibration_report) {
    html +=
        "<th>calibration RMS (px)</th><th>coverage</th><th>wand samples</th><th>ray accuracy "
        "(mm)</th>";
  }
  html += "</tr>\n";
  for (int c = 0; c < f.num_cameras; ++c) {
    std::string image = "–", focal = "–", position = "–";
    if (f.calibration) {
      const Camera& camera = f.calibration->cameras[c];
      image = std::to_string(camera.width) + " × " + std::to_string(camera.height);
      focal = Format("%.1f", camera.intrinsics.fx);
      const Eigen::Vector3d p = camera.CenterInWorld();
      position = Format("%.3f, ", p.x()) + Format("%.3f, ", p.y()) + Format("%.3f", p.z());
    }
    const bool has_rms = c < static_cast<int>(f.camera_reprojection_rms_px.size());
    html += "<tr><td>" + HtmlEscape(f.camera_ids[c]) + "</td><td>" + image + "</td><td>" + focal +
            "</td><td>" + position + "</td><td>" +
            (has_rms && std::isfinite(f.camera_reprojection_rms_px[c])
                 ? Format("%.3f", f.camera_reprojection_rms_px[c])
                 : "–") +
            "</td><td>" + (has_rms ? std::to_string(f.camera_rays[c]) : "–") + "</td><td>" +
            (c < static_cast<int>(f.camera_missing_frames.size())
                 ? std::to_string(f.camera_missing_frames[c])
                 : "–") +
            "</td>";
    if (f.calibration_report) {
      const CalibrationReportCamera* found = nullptr;
      for (const CalibrationReportCamera& r : f.calibration_report->cameras) {
        if (r.id == f.camera_ids[c]) found = &r;
      }
      const auto number = [](const char* format, double v) {
        return std::isfinite(v) ? Format(format, v) : std::string("–");
      };
      html += found ? "<td>" + number("%.3f", found->rms_px) + "</td><td>" +
                          number("%.0f %%", 100 * found->coverage) + "</td><td>" +
                          std::to_string(found->samples) + "</td><td>" +
                          number("%.2f", found->ray_accuracy_mm) + "</td>"
                    : "<td colspan=\"4\">not in the calibration report</td>";
    }
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

// A plot's container: the script draws into it, unless the data are missing,
// which the container then says (statically, so it reads without scripts).
std::string PlotSection(const TrialFigures& f, const char* section, const char* title,
                        std::initializer_list<const char*> also_needs = {}) {
  std::string missing;
  for (const char* s : also_needs) {
    if (f.missing.contains(s)) missing = f.missing.at(s);
  }
  if (f.missing.contains(section)) missing = f.missing.at(section);
  std::string html = "<section class=\"plot-section\" id=\"section-" + std::string(section) +
                     "\">\n<h2>" + title + "</h2>\n";
  if (!missing.empty()) {
    html += "<p class=\"missing\" data-missing=\"" + std::string(section) +
            "\">Not shown: " + HtmlEscape(missing) + ".</p>\n";
  } else {
    html += "<div class=\"plot\" data-plot=\"" + std::string(section) + "\"></div>\n";
  }
  return html + "</section>\n";
}

// The figures an index of reports lists (index_page.h reads them back):
// key=value pairs separated by ';' in one <meta> of the head.
std::string SummaryMeta(const TrialInputs& inputs, const TrialFigures& f) {
  std::string content = "trial=" + inputs.trial_name;
  const auto add = [&](const char* key, const std::string& value) {
    content += std::string(";") + key + "=" + value;
  };
  add("frames", std::to_string(f.num_frames));
  add("rate_hz", Format("%g", f.frame_rate_hz));
  add("duration_s", Format("%.2f", f.num_frames / f.frame_rate_hz));
  add("cameras", std::to_string(f.num_cameras));
  add("markers", inputs.labels ? std::to_string(inputs.labels->num_markers()) : "");
  add("measured_pct", inputs.labels ? Format("%.1f", 100 * f.measured_fraction) : "");
  add("gaps", inputs.labels ? std::to_string(f.gaps) : "");
  std::vector<float> rms;
  for (float v : f.ik_rms_mm) {
    if (std::isfinite(v)) rms.push_back(v);
  }
  std::sort(rms.begin(), rms.end());
  add("ik_rms_median_mm", rms.empty() ? "" : Format("%.2f", rms[rms.size() / 2]));
  add("failed_poses", inputs.pose ? std::to_string(f.failed_poses) : "");
  add("warnings", std::to_string(f.warnings.size()));
  add("not_drawn", std::to_string(f.missing.size()));
  return "<meta name=\"mc-report-summary\" content=\"" + HtmlEscape(content) + "\">\n";
}

}  // namespace

std::string HtmlEscape(std::string_view text) { return MarkupEscape(text); }

std::string ScriptEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    out += text[i];
    // "<\/" is "</" to JavaScript (strings, templates, regular expressions).
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') out += '\\';
  }
  return out;
}

std::string JsonScriptEscape(std::string_view json) {
  std::string out;
  out.reserve(json.size());
  for (char c : json) {
    if (c == '<') {
      out += "\\u003c";  // only inside JSON strings, where it reads back as '<'
    } else {
      out += c;
    }
  }
  return out;
}

std::string RenderReportPage(const TrialInputs& inputs, const TrialFigures& figures,
                             std::string_view data_json, std::string_view blob_base64,
                             std::string_view script) {
  std::string html;
  html.reserve(data_json.size() + blob_base64.size() + script.size() + 65536);
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<meta name=\"generator\" content=\"mc-report " + std::string(kVersion) + "\">\n";
  html += SummaryMeta(inputs, figures);
  html += "<title>" + HtmlEscape(inputs.trial_name) + " · mc-report</title>\n</head>\n<body>\n";
  html += "<header><h1>" + HtmlEscape(inputs.trial_name) +
          "</h1><p class=\"subtitle\">trial report by mc-report " + kVersion + "</p></header>\n";
  html += "<section id=\"section-summary\">\n<h2>Summary</h2>\n" + SummaryTable(inputs, figures) +
          "</section>\n";
  html += "<section id=\"section-viewer\">\n<h2>3D view</h2>\n";
  html +=
      "<noscript><p class=\"missing\">The 3D view and the plots need JavaScript.</p></noscript>\n";
  for (const char* section : {kSectionMarkers, kSectionSkeleton, kSectionPoints, kSectionCameras}) {
    if (figures.missing.contains(section)) {
      html += "<p class=\"missing\" data-missing=\"" + std::string(section) + "\">Not drawn (" +
              section + "): " + HtmlEscape(figures.missing.at(section)) + ".</p>\n";
    }
  }
  html += "<div id=\"viewer\"></div>\n</section>\n";
  html += PlotSection(figures, kSectionTimeline, "Marker timeline");
  html += PlotSection(figures, kSectionLabelResidual, "Labeling residual");
  html += PlotSection(figures, kSectionIkResidual, "IK residual");
  html += PlotSection(figures, kSectionJointAngles, "Joint angles");
  html += PlotSection(figures, kSectionCentroids, "Centroids per camera");
  html += PlotSection(figures, kSectionReprojection, "Reprojection residuals");
  if (figures.calibration_report) {
    html +=
        "<section class=\"plot-section\" id=\"section-calibration\">\n<h2>Calibration report</h2>\n"
        "<p>" +
        HtmlEscape(figures.calibration_report->path) +
        Format(": reprojection RMS %.3f px over all cameras.</p>\n",
               figures.calibration_report->rms_px) +
        "<div class=\"plot\" data-plot=\"calibration\"></div>\n</section>\n";
  }
  html += "<section id=\"section-cameras\">\n<h2>Cameras</h2>\n" + CamerasTable(figures);
  if (figures.missing.contains(kSectionCameras)) {
    html += "<p class=\"missing\" data-missing=\"cameras\">No calibration: " +
            HtmlEscape(figures.missing.at(kSectionCameras)) + ".</p>\n";
  }
  html += "</section>\n";
  html += "<section id=\"section-files\">\n<h2>Files and provenance</h2>\n" + FilesTable(inputs) +
          "</section>\n";
  html += "<script type=\"application/json\" id=\"mc-data\">";
  html += JsonScriptEscape(data_json);
  html += "</script>\n<script type=\"text/plain\" id=\"mc-blob\">";
  html += blob_base64;
  html += "</script>\n<script>";
  html += ScriptEscape(script);
  html += "</script>\n</body>\n</html>\n";
  return html;
}

}  // namespace mc
