// SubjectCalibrationSummary's text report (stderr) and JSON (--report).
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/util/json_object.h"
#include "core/util/json_text.h"
#include "pipeline/subject/subject_calibration.h"

namespace mc {
namespace {

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

std::string Mm(double metres) { return std::isfinite(metres) ? Format("%.2f", 1e3 * metres) : "-"; }

std::string JsonVector(const Eigen::Vector3d& v) {
  return JsonArray({JsonNumberExact(v[0]), JsonNumberExact(v[1]), JsonNumberExact(v[2])});
}

// A joint fit's Ceres figures (the report's "solver" and its stages).
std::string SolverJson(const SubjectBundleSummary& fit) {
  return JsonObject()
      .Add("iterations", fit.iterations)
      .Add("initial_cost", fit.initial_cost)
      .Add("final_cost", fit.final_cost)
      .Add("report", fit.message)
      .str();
}

}  // namespace

std::string SubjectCalibrationSummary::Report() const {
  std::ostringstream out;
  out << "subject calibration of '" << template_name << "': " << num_trials << " trial(s), "
      << frames_total << " frames, " << frames_candidates << " with enough markers, " << frames_used
      << " fitted; " << num_markers << " markers, " << num_scales << " segment scales"
      << (symmetric ? " (symmetric)" : "") << "\n";
  if (free_stage.iterations > 0) {  // two fits, the lower cost kept
    out << "  joint fit bounded by the joint limits from the start"
        << (free_stage_kept ? "" : " (kept)") << ": " << bounded_from_start.message << "\n";
    out << "  joint fit first without the bound: " << free_stage.message << "\n";
    out << "    then bounded" << (free_stage_kept ? " (kept)" : "")
        << (free_stage_screened ? " (screen only: behind the first fit)" : "") << ": "
        << free_stage_rest.message << "\n";
  } else {
    out << "  joint fit: " << bundle.message << "\n";
  }
  out << "  residual RMS: template " << Mm(template_rms_m) << " mm -> calibrated "
      << Mm(calibration_rms_m) << " mm on the fitted frames; " << Mm(all_frames_rms_m)
      << " mm RMS, " << Mm(all_frames_max_m) << " mm max over all usable frames (IK)\n";
  out << "  segment            template   calibrated  change   sigma\n";
  for (const SegmentResult& s : segments) {
    char line[160];
    std::snprintf(line, sizeof(line), "  %-18s %7.1f mm %7.1f mm %+6.1f %% %5.1f %%%s\n",
                  s.link.c_str(), 1e3 * s.template_length_m, 1e3 * s.length_m,
                  s.template_length_m > 0 ? 100 * (s.length_m / s.template_length_m - 1) : 0.0,
                  100 * s.sigma_relative,
                  s.determined ? "" : "  (undetermined: held near the template)");
    out << line;
  }
  out << "  marker   link               moved    fit    RMS    max (mm; fit: the fitted frames, "
         "RMS and max: all frames by IK)\n";
  for (const MarkerResult& m : markers) {
    char line[200];
    std::snprintf(
        line, sizeof(line), "  %-8s %-18s %6s %6s %6s %6s%s\n", m.name.c_str(), m.link.c_str(),
        m.template_offset_known ? Mm((m.offset - m.template_offset).norm()).c_str() : "new",
        Mm(m.calibration_rms_m).c_str(), Mm(m.all_rms_m).c_str(), Mm(m.all_max_m).c_str(),
        m.determined ? (m.unobservable_turn.empty()
                            ? ""
                            : ("  (turns unseen " + m.unobservable_turn + ")").c_str())
                     : "  (undetermined)");
    out << line;
  }
  if (!undetermined.empty()) {
    out << "  not determined by the data (held at the template): ";
    for (size_t i = 0; i < undetermined.size(); ++i) out << (i ? ", " : "") << undetermined[i];
    out << "\n";
  }
  for (const WidenedLimit& w : widened_limits) {
    const double unit = w.rotational ? 180 / M_PI : 1e3;  // degrees or mm
    char line[300];
    std::snprintf(line, sizeof(line),
                  "  joint limit widened: %s %s %.1f -> %.1f %s (past it in %d fitted frames, "
                  "%d by IK; RMS there %s -> %s mm)\n",
                  w.coordinate.c_str(), w.upper ? "upper" : "lower", unit * w.template_limit,
                  unit * w.limit, w.rotational ? "deg" : "mm", w.fitted_frames, w.frames,
                  Mm(w.rms_at_limit_m).c_str(), Mm(w.rms_widened_m).c_str());
    out << line;
  }
  for (const DecoyResult& d : decoys) {
    char line[200];
    std::snprintf(line, sizeof(line),
                  "  decoy %s on %s at [%.0f, %.0f, %.0f] mm: an unlabeled point moves with it in "
                  "%.0f %% of the frames searched (spread %.1f mm)\n",
                  d.decoy.name.c_str(), d.link.c_str(), 1e3 * d.decoy.marker_in_link.x(),
                  1e3 * d.decoy.marker_in_link.y(), 1e3 * d.decoy.marker_in_link.z(),
                  100 * d.frame_fraction, 1e3 * d.spread_m);
    out << line;
  }
  for (const std::string& w : warnings) out << "  warning: " << w << "\n";
  out << "  " << Format("%.2f", seconds) << " s";
  return out.str();
}

JsonObject SubjectCalibrationSummary::AsJsonObject() const {
  JsonObject json;
  json.Add("format", "mc.subject_report").Add("format_version", 1);
  json.Add("template", template_name).Add("trials", num_trials).Add("frames_total", frames_total);
  json.Add("frames_candidates", frames_candidates).Add("frames_used", frames_used);
  json.AddBool("symmetric", symmetric);
  json.AddJson("solver", SolverJson(bundle));
  if (free_stage.iterations > 0) {
    json.AddBool("free_stage_kept", free_stage_kept);
    json.AddBool("free_stage_screened", free_stage_screened);
    json.AddJson("solver_bounded_from_start", SolverJson(bounded_from_start));
    json.AddJson("solver_free_stage", SolverJson(free_stage));
    json.AddJson("solver_free_stage_rest", SolverJson(free_stage_rest));
  }
  json.Add("template_rms_m", template_rms_m).Add("calibration_rms_m", calibration_rms_m);
  json.Add("all_frames_rms_m", all_frames_rms_m).Add("all_frames_max_m", all_frames_max_m);
  std::vector<std::string> segment_json;
  for (const SegmentResult& s : segments) {
    segment_json.push_back(
        JsonObject()
            .Add("link", s.link)
            .Add("parent", s.parent)
            .Add("scale", s.scale_name)
            .Add("template_length_m", s.template_length_m)
            .Add("length_m", s.length_m)
            .Add("change", s.template_length_m > 0 ? s.length_m / s.template_length_m - 1 : 0)
            .Add("sigma", s.sigma_relative)
            .AddBool("determined", s.determined)
            .str());
  }
  json.AddJson("segments", JsonArray(segment_json));
  std::vector<std::string> marker_json;
  for (const MarkerResult& m : markers) {
    JsonObject marker;
    marker.Add("name", m.name).Add("link", m.link);
    marker.AddJson("template_offset_m",
                   m.template_offset_known ? JsonVector(m.template_offset) : "null");
    marker.AddJson("offset_m", JsonVector(m.offset)).AddJson("sigma_m", JsonVector(m.sigma_m));
    marker.AddBool("determined", m.determined);
    marker.AddJson("unobservable_turn",
                   m.unobservable_turn.empty() ? "null" : JsonString(m.unobservable_turn));
    marker.Add("calibration_frames", m.calibration_frames)
        .Add("calibration_rms_m", m.calibration_rms_m)
        .Add("calibration_max_m", m.calibration_max_m);
    marker.Add("all_frames", m.all_frames).Add("rms_m", m.all_rms_m).Add("max_m", m.all_max_m);
    marker_json.push_back(marker.str());
  }
  json.AddJson("markers", JsonArray(marker_json));
  json.AddJson("undetermined", JsonStringArray(undetermined));
  std::vector<std::string> limit_json;
  for (const WidenedLimit& w : widened_limits) {
    limit_json.push_back(JsonObject()
                             .Add("coordinate", w.coordinate)
                             .Add("side", w.upper ? "upper" : "lower")
                             .Add("unit", w.rotational ? "rad" : "m")
                             .Add("template_limit", w.template_limit)
                             .Add("limit", w.limit)
                             .Add("fitted_frames", w.fitted_frames)
                             .Add("frames", w.frames)
                             .Add("rms_at_limit_m", w.rms_at_limit_m)
                             .Add("rms_widened_m", w.rms_widened_m)
                             .str());
  }
  json.AddJson("widened_limits", JsonArray(limit_json));
  std::vector<std::string> decoy_json;
  for (const DecoyResult& d : decoys) {
    decoy_json.push_back(JsonObject()
                             .Add("name", d.decoy.name)
                             .Add("link", d.link)
                             .AddJson("offset_m", JsonVector(d.decoy.marker_in_link))
                             .Add("frame_fraction", d.frame_fraction)
                             .Add("spread_m", d.spread_m)
                             .str());
  }
  json.AddJson("decoys", JsonArray(decoy_json));
  json.AddJson("warnings", JsonStringArray(warnings));
  json.Add("seconds", seconds);
  return json;
}

std::string SubjectCalibrationSummary::Json() const { return AsJsonObject().str() + "\n"; }

}  // namespace mc
