// SubjectCalibrationSummary's text report (stderr) and JSON (--report).
#include <cmath>
#include <cstdio>
#include <sstream>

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
  return "[" + JsonNumber(v[0]) + ", " + JsonNumber(v[1]) + ", " + JsonNumber(v[2]) + "]";
}

}  // namespace

std::string SubjectCalibrationSummary::Report() const {
  std::ostringstream out;
  out << "subject calibration of '" << template_name << "': " << num_trials << " trial(s), "
      << frames_total << " frames, " << frames_candidates << " with enough markers, " << frames_used
      << " fitted; " << num_markers << " markers, " << num_scales << " segment scales"
      << (symmetric ? " (symmetric)" : "") << "\n";
  out << "  joint fit: " << bundle.message << "\n";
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
  for (const std::string& w : warnings) out << "  warning: " << w << "\n";
  out << "  " << Format("%.2f", seconds) << " s";
  return out.str();
}

std::string SubjectCalibrationSummary::ToJson() const {
  std::ostringstream out;
  out << "{\n  \"format\": \"mc.subject_report\",\n  \"format_version\": 1,\n"
      << "  \"template\": " << JsonString(template_name) << ",\n"
      << "  \"trials\": " << num_trials << ",\n  \"frames_total\": " << frames_total
      << ",\n  \"frames_candidates\": " << frames_candidates
      << ",\n  \"frames_used\": " << frames_used
      << ",\n  \"symmetric\": " << (symmetric ? "true" : "false")
      << ",\n  \"solver\": {\"iterations\": " << bundle.iterations
      << ", \"initial_cost\": " << JsonNumber(bundle.initial_cost)
      << ", \"final_cost\": " << JsonNumber(bundle.final_cost)
      << ", \"report\": " << JsonString(bundle.message) << "},\n"
      << "  \"template_rms_m\": " << JsonNumber(template_rms_m)
      << ",\n  \"calibration_rms_m\": " << JsonNumber(calibration_rms_m)
      << ",\n  \"all_frames_rms_m\": " << JsonNumber(all_frames_rms_m)
      << ",\n  \"all_frames_max_m\": " << JsonNumber(all_frames_max_m) << ",\n  \"segments\": [";
  for (size_t i = 0; i < segments.size(); ++i) {
    const SegmentResult& s = segments[i];
    out << (i ? ",\n" : "\n") << "    {\"link\": " << JsonString(s.link)
        << ", \"parent\": " << JsonString(s.parent) << ", \"scale\": " << JsonString(s.scale_name)
        << ", \"template_length_m\": " << JsonNumber(s.template_length_m)
        << ", \"length_m\": " << JsonNumber(s.length_m) << ", \"change\": "
        << JsonNumber(s.template_length_m > 0 ? s.length_m / s.template_length_m - 1 : 0)
        << ", \"sigma\": " << JsonNumber(s.sigma_relative)
        << ", \"determined\": " << (s.determined ? "true" : "false") << "}";
  }
  out << "\n  ],\n  \"markers\": [";
  for (size_t i = 0; i < markers.size(); ++i) {
    const MarkerResult& m = markers[i];
    out << (i ? ",\n" : "\n") << "    {\"name\": " << JsonString(m.name)
        << ", \"link\": " << JsonString(m.link) << ", \"template_offset_m\": "
        << (m.template_offset_known ? JsonVector(m.template_offset) : "null")
        << ", \"offset_m\": " << JsonVector(m.offset) << ", \"sigma_m\": " << JsonVector(m.sigma_m)
        << ", \"determined\": " << (m.determined ? "true" : "false") << ", \"unobservable_turn\": "
        << (m.unobservable_turn.empty() ? "null" : JsonString(m.unobservable_turn))
        << ", \"calibration_frames\": " << m.calibration_frames
        << ", \"calibration_rms_m\": " << JsonNumber(m.calibration_rms_m)
        << ", \"calibration_max_m\": " << JsonNumber(m.calibration_max_m)
        << ", \"all_frames\": " << m.all_frames << ", \"rms_m\": " << JsonNumber(m.all_rms_m)
        << ", \"max_m\": " << JsonNumber(m.all_max_m) << "}";
  }
  out << "\n  ],\n  \"undetermined\": [";
  for (size_t i = 0; i < undetermined.size(); ++i)
    out << (i ? ", " : "") << JsonString(undetermined[i]);
  out << "],\n  \"warnings\": [";
  for (size_t i = 0; i < warnings.size(); ++i) out << (i ? ", " : "") << JsonString(warnings[i]);
  out << "],\n  \"seconds\": " << JsonNumber(seconds) << "\n}\n";
  return out.str();
}

}  // namespace mc
