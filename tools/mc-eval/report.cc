#include "tools/mc-eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

namespace mc {

std::string FormatNumber(double value, int digits) {
  if (!std::isfinite(value)) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, value);
  return buffer;
}

std::string FormatPercent(double fraction) {
  if (!std::isfinite(fraction)) return "n/a %";
  const double percent = 100.0 * fraction;
  char buffer[64];
  if (percent != 0 && std::fabs(percent) < 0.1) {
    std::snprintf(buffer, sizeof(buffer), "%.2g %%", percent);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%.1f %%", percent);
  }
  return buffer;
}

namespace {

std::string Signed(double value) {
  if (!std::isfinite(value)) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%+.3f", value);
  return buffer;
}

}  // namespace

std::string FormatTable(const CentroidScore& s) {
  std::string out = "centroids  rms " + FormatNumber(s.rms_px) + " px  max " +
                    FormatNumber(s.max_px) + " px  (x " + FormatNumber(s.rms_x_px) + "  y " +
                    FormatNumber(s.rms_y_px) + " px)  bias x " + Signed(s.bias_x_px) + " px  y " +
                    Signed(s.bias_y_px) + " px\n";
  out += "           detected " + FormatPercent(s.detection_rate) + " (" +
         std::to_string(s.matched) + " of " + std::to_string(s.visible) +
         " visible)  false blobs " + std::to_string(s.false_blobs) + " (" +
         FormatNumber(s.false_blob_rate) + " per camera-frame)\n";
  out += "           " + std::to_string(s.frames) + " frames, " + std::to_string(s.cameras) +
         " cameras, " + std::to_string(s.camera_frames) + " camera-frames scored, " +
         std::to_string(s.missing_camera_frames) + " missing skipped\n";
  return out;
}

std::string FormatTable(const PointScore& s) {
  std::string out = "points  rms " + FormatNumber(s.rms_mm) + " mm  max " + FormatNumber(s.max_mm) +
                    " mm  missed " + FormatPercent(s.missed_rate) + "  ghosts " +
                    FormatPercent(s.ghost_rate) + "\n";
  out += "        " + std::to_string(s.frames) + " frames, " + std::to_string(s.points) +
         " points (" + std::to_string(s.ghosts) + " ghosts), " + std::to_string(s.missed) + " of " +
         std::to_string(s.reconstructable) + " reconstructable marker-frames missed\n";
  return out;
}

std::string FormatTable(const LabelScore& s) {
  std::string out = "labels  correct " + FormatPercent(s.correct_rate) + "  wrong " +
                    std::to_string(s.wrong) + "  unlabeled " + std::to_string(s.unlabeled) +
                    "  rms " + FormatNumber(s.rms_mm) + " mm\n";
  out += "        swaps " + std::to_string(s.swaps) + " runs  max " +
         std::to_string(s.swap_max_frames) + " frames  mean " +
         FormatNumber(s.swap_mean_frames, 1) + " frames  wrong while unseen " +
         std::to_string(s.wrong_unseen) + "\n";
  out += "        " + std::to_string(s.frames) + " frames, " + std::to_string(s.markers) +
         " markers, " + std::to_string(s.marker_frames) + " reconstructable marker-frames";
  out += "; correct of the " + std::to_string(s.marker_frames_with_point) + " with a point " +
         FormatPercent(s.correct_rate_with_point);
  if (s.absent_markers > 0) {
    out += ", " + std::to_string(s.absent_markers) + " truth markers absent from the file";
  }
  // The longest wrong runs, by marker and by link (five each at most).
  auto longest = [&](const std::vector<WrongRuns>& runs, const char* what) {
    if (runs.empty()) return;
    std::vector<const WrongRuns*> order;
    for (const WrongRuns& r : runs) order.push_back(&r);
    std::stable_sort(order.begin(), order.end(), [](const WrongRuns* a, const WrongRuns* b) {
      return a->max_frames > b->max_frames;
    });
    out += std::string("\n        longest wrong runs by ") + what + ":";
    for (size_t i = 0; i < order.size() && i < 5; ++i) {
      out += " " + order[i]->name + " " + std::to_string(order[i]->max_frames) + " (from " +
             std::to_string(order[i]->max_first) + ")";
    }
  };
  longest(s.marker_runs, "marker");
  longest(s.link_runs, "link");
  return out + "\n";
}

std::string FormatTable(const PoseScore& s) {
  std::string out = "pose  joint angle rms " + FormatNumber(s.angle_rms_deg) + " deg  max " +
                    FormatNumber(s.angle_max_deg) + " deg  root rms " +
                    FormatNumber(s.root_rms_mm) + " mm  max " + FormatNumber(s.root_max_mm) +
                    " mm\n";
  out += "      marker residual rms " + FormatNumber(s.residual_rms_mm) + " mm  max " +
         FormatNumber(s.residual_max_mm) + " mm  " + std::to_string(s.scored_frames) + " of " +
         std::to_string(s.frames) + " frames scored\n";
  // The worst few joints by RMS (all of them are in the JSON).
  std::vector<size_t> order(s.joints.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const double ra = std::isfinite(s.joints[a].rms_deg) ? s.joints[a].rms_deg : -1;
    const double rb = std::isfinite(s.joints[b].rms_deg) ? s.joints[b].rms_deg : -1;
    return ra > rb;
  });
  const size_t shown = std::min<size_t>(order.size(), 5);
  if (shown > 0) {
    out += "      worst joints (rms / max deg):";
    for (size_t i = 0; i < shown; ++i) {
      const JointScore& j = s.joints[order[i]];
      out += "  " + j.name + " " + FormatNumber(j.rms_deg) + "/" + FormatNumber(j.max_deg);
    }
    out += "\n";
  }
  return out;
}

std::string FormatTable(const LabelAgreement& s) {
  std::string out = "labels agreement  same " + FormatPercent(s.agree_rate) + "  differ " +
                    std::to_string(s.differ) + "  only in file " + std::to_string(s.only_a) +
                    "  only in --against " + std::to_string(s.only_b) + "  rms " +
                    FormatNumber(s.rms_mm) + " mm\n";
  out += "                  " + std::to_string(s.frames) + " frames, " + std::to_string(s.markers) +
         " markers, " + std::to_string(s.marker_frames) + " marker-frames labeled in either\n";
  return out;
}

void AppendJson(const CentroidScore& s, JsonObject* json) {
  json->Add("frames", s.frames)
      .Add("cameras", s.cameras)
      .Add("camera_frames", s.camera_frames)
      .Add("missing_camera_frames", s.missing_camera_frames)
      .Add("visible", s.visible)
      .Add("matched", s.matched)
      .Add("centroids", s.centroids)
      .Add("false_blobs", s.false_blobs)
      .Add("rms_px", s.rms_px)
      .Add("max_px", s.max_px)
      .Add("rms_x_px", s.rms_x_px)
      .Add("rms_y_px", s.rms_y_px)
      .Add("bias_x_px", s.bias_x_px)
      .Add("bias_y_px", s.bias_y_px)
      .Add("detection_rate", s.detection_rate)
      .Add("false_blob_rate", s.false_blob_rate);
}

void AppendJson(const PointScore& s, JsonObject* json) {
  json->Add("frames", s.frames)
      .Add("points", s.points)
      .Add("matched", s.matched)
      .Add("ghosts", s.ghosts)
      .Add("reconstructable", s.reconstructable)
      .Add("missed", s.missed)
      .Add("rms_mm", s.rms_mm)
      .Add("max_mm", s.max_mm)
      .Add("missed_rate", s.missed_rate)
      .Add("ghost_rate", s.ghost_rate);
}

void AppendJson(const LabelScore& s, JsonObject* json) {
  json->Add("frames", s.frames)
      .Add("markers", s.markers)
      .Add("absent_markers", s.absent_markers)
      .Add("marker_frames", s.marker_frames)
      .Add("correct", s.correct)
      .Add("wrong", s.wrong)
      .Add("unlabeled", s.unlabeled)
      .Add("wrong_unseen", s.wrong_unseen)
      .Add("correct_rate", s.correct_rate)
      .Add("marker_frames_with_point", s.marker_frames_with_point)
      .Add("correct_with_point", s.correct_with_point)
      .Add("correct_rate_with_point", s.correct_rate_with_point)
      .Add("swaps", s.swaps)
      .Add("swap_max_frames", s.swap_max_frames)
      .Add("swap_mean_frames", s.swap_mean_frames)
      .Add("rms_mm", s.rms_mm)
      .Add("max_mm", s.max_mm);
  for (const WrongRuns& r : s.marker_runs) {
    json->Add("wrong_frames." + r.name, r.frames)
        .Add("wrong_runs." + r.name, r.runs)
        .Add("wrong_max_frames." + r.name, r.max_frames)
        .Add("wrong_max_first." + r.name, r.max_first);
  }
  for (const WrongRuns& r : s.link_runs) {
    json->Add("link_wrong_frames." + r.name, r.frames)
        .Add("link_wrong_max_frames." + r.name, r.max_frames)
        .Add("link_wrong_max_first." + r.name, r.max_first);
  }
}

void AppendJson(const PoseScore& s, JsonObject* json) {
  json->Add("frames", s.frames)
      .Add("scored_frames", s.scored_frames)
      .Add("unscored_frames", s.unscored_frames)
      .Add("joints", static_cast<int64_t>(s.joints.size()))
      .Add("angle_rms_deg", s.angle_rms_deg)
      .Add("angle_max_deg", s.angle_max_deg)
      .Add("root_rms_mm", s.root_rms_mm)
      .Add("root_max_mm", s.root_max_mm)
      .Add("residual_rms_mm", s.residual_rms_mm)
      .Add("residual_max_mm", s.residual_max_mm);
  for (const JointScore& j : s.joints) json->Add("joint_rms_deg." + j.name, j.rms_deg);
  for (const JointScore& j : s.joints) json->Add("joint_max_deg." + j.name, j.max_deg);
}

void AppendJson(const LabelAgreement& s, JsonObject* json) {
  json->Add("frames", s.frames)
      .Add("markers", s.markers)
      .Add("marker_frames", s.marker_frames)
      .Add("agree", s.agree)
      .Add("differ", s.differ)
      .Add("only_a", s.only_a)
      .Add("only_b", s.only_b)
      .Add("agree_rate", s.agree_rate)
      .Add("rms_mm", s.rms_mm)
      .Add("max_mm", s.max_mm);
}

}  // namespace mc
