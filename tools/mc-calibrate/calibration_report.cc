#include "tools/mc-calibrate/calibration_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/util/json_object.h"
#include "core/util/json_text.h"
#include "core/util/statistics.h"

namespace mc {
namespace {

std::string Number(double value, int digits = 4) { return JsonNumber(value, digits); }

}  // namespace

CalibrationReport BuildCalibrationReport(const WandBundle& bundle, const Wand& wand,
                                         const std::vector<int64_t>& sightings_per_camera,
                                         const WandBundleAdjustmentSummary& adjustment,
                                         const CalibrationReportOptions& options) {
  CalibrationReport report;
  report.grid_columns = options.grid_columns;
  report.grid_rows = options.grid_rows;
  report.adjustment = adjustment;
  const int C = static_cast<int>(bundle.cameras.size());
  std::vector<double> sum_squares(C, 0);
  std::vector<std::vector<double>> depths(C);
  report.cameras.resize(C);
  for (int c = 0; c < C; ++c) {
    report.cameras[c].id = bundle.cameras[c].id;
    report.cameras[c].sightings =
        c < static_cast<int>(sightings_per_camera.size()) ? sightings_per_camera[c] : 0;
    report.cameras[c].grid.assign(options.grid_columns * options.grid_rows, 0);
  }
  double total_squares = 0;
  int64_t total = 0;
  for (const WandObservation& o : bundle.observations) {
    CameraReport& camera_report = report.cameras[o.camera];
    if (o.outlier) {
      ++camera_report.outliers;
      continue;
    }
    const Camera& camera = bundle.cameras[o.camera];
    const double r = WandResidualPx(bundle, wand, o);
    sum_squares[o.camera] += r * r;
    total_squares += r * r;
    ++total;
    ++camera_report.samples;
    const int column =
        std::clamp(static_cast<int>(o.pixel.x() / camera.width * options.grid_columns), 0,
                   options.grid_columns - 1);
    const int row = std::clamp(static_cast<int>(o.pixel.y() / camera.height * options.grid_rows), 0,
                               options.grid_rows - 1);
    ++camera_report.grid[row * options.grid_columns + column];
    const Eigen::Matrix<double, 6, 1>& pose = bundle.wand_poses[o.wand];
    const Eigen::Vector3d point =
        pose.head<3>() + wand.marker_position_m[o.marker] * pose.tail<3>();
    depths[o.camera].push_back((camera.camera_from_world() * point).z());
  }
  report.rms_px = total > 0 ? std::sqrt(total_squares / total) : 0;
  std::vector<double> camera_rms;
  for (int c = 0; c < C; ++c) {
    CameraReport& r = report.cameras[c];
    r.rms_px = r.samples > 0 ? std::sqrt(sum_squares[c] / r.samples) : 0;
    int covered = 0;
    for (int n : r.grid) covered += n > 0;
    r.coverage = static_cast<double>(covered) / r.grid.size();
    r.median_depth_m = Median(depths[c], 0.0);
    const CameraIntrinsics& k = bundle.cameras[c].intrinsics;
    r.ray_accuracy_mm = 1000 * r.rms_px / (0.5 * (k.fx + k.fy)) * r.median_depth_m;
    if (r.samples > 0) camera_rms.push_back(r.rms_px);
  }
  const double median_rms = Median(camera_rms, 0.0);
  std::vector<double> coverages;
  for (const CameraReport& r : report.cameras) coverages.push_back(r.coverage);
  const double median_coverage = Median(coverages, 0.0);
  for (const CameraReport& r : report.cameras) {
    if (r.coverage < options.min_coverage ||
        r.coverage < options.relative_coverage * median_coverage) {
      report.warnings.push_back(
          "camera " + r.id + " is poorly covered: wand samples in " + Number(100 * r.coverage, 3) +
          " % of its image grid (median camera " + Number(100 * median_coverage, 3) +
          " %); wave the wand near the edges of its view");
    }
    if (r.rms_px > options.residual_outlier_factor * median_rms &&
        r.rms_px > options.min_residual_warning_px) {
      report.warnings.push_back("camera " + r.id + " stands out: reprojection RMS " +
                                Number(r.rms_px) + " px against a median of " + Number(median_rms) +
                                " px; check its focus, its mount, or reflections in its view");
    }
  }

  // Wand length from free triangulation: what the calibration measures.
  std::vector<std::array<std::vector<Ray>, 3>> rays(bundle.wand_poses.size());
  for (const WandObservation& o : bundle.observations) {
    if (o.outlier) continue;
    Ray ray;
    if (PixelToRay(bundle.cameras[o.camera], o.pixel, &ray)) rays[o.wand][o.marker].push_back(ray);
  }
  double sum = 0, sum_sq = 0;
  int64_t n = 0;
  const int end = wand.last_marker();
  for (const auto& frame : rays) {
    Eigen::Vector3d first, last;
    if (frame[0].size() < 2 || frame[end].size() < 2) continue;
    if (!IntersectRays(frame[0].data(), static_cast<int>(frame[0].size()), &first) ||
        !IntersectRays(frame[end].data(), static_cast<int>(frame[end].size()), &last))
      continue;
    const double length_mm = 1000 * (last - first).norm();
    sum += length_mm;
    sum_sq += length_mm * length_mm;
    ++n;
  }
  report.wand_frames = n;
  report.wand_length_nominal_mm = 1000 * wand.length_m();
  if (n > 0) {
    report.wand_length_mean_mm = sum / n;
    report.wand_length_sd_mm =
        n > 1 ? std::sqrt(std::max(0.0, (sum_sq - sum * sum / n) / (n - 1))) : 0;
  }
  return report;
}

void CalibrationReport::AddMoves(const CameraMoves& camera_moves) {
  refined = true;
  moves = camera_moves;
  for (const CameraMove& move : moves.cameras) {
    if (!move.moved) continue;
    warnings.push_back("camera " + move.id + " moved: centre " + Number(move.shift_mm, 3) +
                       " mm, orientation " + Number(move.rotation_deg, 3) +
                       " deg from the previous calibration (thresholds " +
                       Number(moves.moved_mm, 3) + " mm, " + Number(moves.moved_deg, 3) + " deg)");
  }
  if (2 * moves.unmoved < static_cast<int>(moves.cameras.size())) {
    warnings.push_back("only " + std::to_string(moves.unmoved) + " of " +
                       std::to_string(moves.cameras.size()) +
                       " cameras agree with the previous calibration: the world frame was "
                       "fitted to them; with most cameras moved, calibrate from scratch with a "
                       "floor trial");
  }
}

std::string CalibrationReport::Report() const {
  std::ostringstream out;
  out << "camera      samples  outliers  RMS px  coverage  ray mm  depth m";
  if (two_marker_wand) out << "  crowded  ambiguous";
  out << "\n";
  for (const CameraReport& r : cameras) {
    char line[200];
    std::snprintf(line, sizeof(line), "%-10s %8lld %9lld %7.3f %8.0f%% %7.3f %8.2f", r.id.c_str(),
                  static_cast<long long>(r.samples), static_cast<long long>(r.outliers), r.rms_px,
                  100 * r.coverage, r.ray_accuracy_mm, r.median_depth_m);
    out << line;
    if (two_marker_wand) {
      std::snprintf(line, sizeof(line), " %8lld %10lld", static_cast<long long>(r.crowded),
                    static_cast<long long>(r.ambiguous_ends));
      out << line;
    }
    out << "\n";
  }
  out << "reprojection RMS " << Number(rms_px) << " px over all cameras; wand length "
      << Number(wand_length_mean_mm, 6) << " mm (nominal " << Number(wand_length_nominal_mm, 6)
      << ", error " << Number(wand_length_mean_mm - wand_length_nominal_mm, 3) << ", SD "
      << Number(wand_length_sd_mm, 3) << " mm) over " << wand_frames << " frames\n";
  out << "bundle adjustment: " << adjustment.rounds << " rounds, " << adjustment.iterations
      << " iterations, " << adjustment.outliers << " of " << adjustment.observations
      << " observations dropped (threshold " << Number(adjustment.outlier_threshold_px, 3)
      << " px), RMS " << Number(adjustment.initial_rms_px) << " -> "
      << Number(adjustment.final_rms_px) << " px"
      << (adjustment.converged ? "" : " (did not converge: " + adjustment.message + ")");
  if (refined) {
    out << "\nrefined from the previous calibration (its world frame, fitted to the "
        << moves.unmoved << " cameras that stayed); moved means > " << Number(moves.moved_mm, 3)
        << " mm or > " << Number(moves.moved_deg, 3)
        << " deg:\ncamera      shift mm  turn deg  moved";
    for (const CameraMove& move : moves.cameras) {
      char line[120];
      std::snprintf(line, sizeof(line), "\n%-10s %9.3f %9.4f  %s", move.id.c_str(), move.shift_mm,
                    move.rotation_deg, move.moved ? "MOVED" : "-");
      out << line;
    }
  } else if (has_floor) {
    out << "\nworld frame: " << floor_markers << " floor markers, rigid fit RMS "
        << Number(floor_fit_rms_mm, 3) << " mm";
  } else {
    out << "\nworld frame: no floor trial; origin at the wave's centre, z the cameras' mean up";
  }
  for (const std::string& w : warnings) out << "\nwarning: " << w;
  return out.str();
}

std::string CalibrationReport::Json() const {
  JsonObject json;
  json.Add("format", "mc.calibration_report").Add("format_version", 1);
  json.AddJson("grid", JsonObject().Add("columns", grid_columns).Add("rows", grid_rows).str());
  std::vector<std::string> camera_json;
  for (const CameraReport& r : cameras) {
    std::vector<std::string> grid_json;
    for (int row = 0; row < grid_rows; ++row) {
      std::vector<std::string> counts;
      for (int column = 0; column < grid_columns; ++column) {
        counts.push_back(std::to_string(r.grid[row * grid_columns + column]));
      }
      grid_json.push_back(JsonArray(counts));
    }
    camera_json.push_back(JsonObject()
                              .Add("id", r.id)
                              .Add("sightings", r.sightings)
                              .Add("samples", r.samples)
                              .Add("outliers", r.outliers)
                              .Add("rms_px", r.rms_px, 6)
                              .Add("coverage", r.coverage, 4)
                              .Add("median_depth_m", r.median_depth_m, 4)
                              .Add("ray_accuracy_mm", r.ray_accuracy_mm, 4)
                              .Add("crowded_camera_frames", r.crowded)
                              .Add("ambiguous_end_sightings", r.ambiguous_ends)
                              .AddJson("grid", JsonArray(grid_json))
                              .str());
  }
  json.AddJson("cameras", JsonArray(camera_json));
  json.Add("rms_px", rms_px, 6);
  json.AddJson("wand", JsonObject()
                           .Add("markers", two_marker_wand ? 2 : 3)
                           .Add("frames", wand_frames)
                           .Add("length_nominal_mm", wand_length_nominal_mm, 8)
                           .Add("length_mean_mm", wand_length_mean_mm, 8)
                           .Add("length_sd_mm", wand_length_sd_mm, 6)
                           .str());
  json.AddJson("bundle_adjustment", JsonObject()
                                        .Add("rounds", adjustment.rounds)
                                        .Add("iterations", adjustment.iterations)
                                        .Add("observations", adjustment.observations)
                                        .Add("outliers", adjustment.outliers)
                                        .Add("initial_rms_px", adjustment.initial_rms_px, 6)
                                        .Add("final_rms_px", adjustment.final_rms_px, 6)
                                        .AddBool("converged", adjustment.converged)
                                        .str());
  json.AddJson(
      "floor",
      has_floor
          ? JsonObject().Add("markers", floor_markers).Add("fit_rms_mm", floor_fit_rms_mm, 6).str()
          : "null");
  std::string refine = "null";
  if (refined) {
    std::vector<std::string> move_json;
    for (const CameraMove& move : moves.cameras) {
      move_json.push_back(JsonObject()
                              .Add("id", move.id)
                              .Add("shift_mm", move.shift_mm, 6)
                              .Add("rotation_deg", move.rotation_deg, 6)
                              .AddBool("moved", move.moved)
                              .str());
    }
    refine = JsonObject()
                 .Add("moved_mm", moves.moved_mm, 6)
                 .Add("moved_deg", moves.moved_deg, 6)
                 .Add("unmoved", moves.unmoved)
                 .AddJson("cameras", JsonArray(move_json))
                 .str();
  }
  json.AddJson("refine", refine);
  json.AddJson("warnings", JsonStringArray(warnings));
  return json.str() + "\n";
}

}  // namespace mc
