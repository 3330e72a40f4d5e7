#include "tools/mc-calibrate/intrinsics_calibration.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "core/util/error.h"
#include "core/util/json_object.h"
#include "core/util/statistics.h"

namespace mc {
namespace {

std::string Fixed(double value, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

const char* ModelName(DistortionModel model) {
  return model == DistortionModel::kK3 ? "k1 k2 p1 p2 k3" : "k1 k2 p1 p2 (k3 = 0)";
}

struct CalibrationRun {
  CameraIntrinsics intrinsics;
  Eigen::Matrix<double, CameraIntrinsics::kNumParams, 1> standard_deviations;
  double rms_px = 0;
  std::vector<double> view_rms_px;  // per used view, in the order given
};

CalibrationRun RunOpenCv(const Board& board, int width, int height,
                         const std::vector<const BoardView*>& views,
                         const IntrinsicsOptions& options) {
  const std::vector<Eigen::Vector3d> corners = board.CornersInBoard();
  std::vector<std::vector<cv::Point3f>> object_points(views.size());
  std::vector<std::vector<cv::Point2f>> image_points(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t i = 0; i < views[v]->corner_ids.size(); ++i) {
      const Eigen::Vector3d& c = corners[views[v]->corner_ids[i]];
      object_points[v].emplace_back(c.x(), c.y(), c.z());
      image_points[v].emplace_back(views[v]->pixels[i].x(), views[v]->pixels[i].y());
    }
  }
  int flags = 0;
  if (options.distortion == DistortionModel::kK1K2) flags |= cv::CALIB_FIX_K3;
  if (options.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  cv::Mat camera_matrix = cv::Mat::eye(3, 3, CV_64F);
  camera_matrix.at<double>(0, 2) = (width - 1) / 2.0;
  camera_matrix.at<double>(1, 2) = (height - 1) / 2.0;
  cv::Mat distortion = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rotations, translations;
  cv::Mat sd_intrinsics, sd_extrinsics, per_view;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100,
                                  DBL_EPSILON);
  CalibrationRun run;
  run.rms_px = cv::calibrateCamera(object_points, image_points, cv::Size(width, height),
                                   camera_matrix, distortion, rotations, translations,
                                   sd_intrinsics, sd_extrinsics, per_view, flags, criteria);
  CameraIntrinsics& k = run.intrinsics;
  k.fx = camera_matrix.at<double>(0, 0);
  k.fy = camera_matrix.at<double>(1, 1);
  k.cx = camera_matrix.at<double>(0, 2);
  k.cy = camera_matrix.at<double>(1, 2);
  const double* d = distortion.ptr<double>();
  k.k1 = d[0];
  k.k2 = d[1];
  k.p1 = d[2];
  k.p2 = d[3];
  k.k3 = distortion.total() > 4 ? d[4] : 0.0;
  for (int i = 0; i < CameraIntrinsics::kNumParams; ++i) {
    run.standard_deviations[i] =
        i < static_cast<int>(sd_intrinsics.total()) ? sd_intrinsics.at<double>(i) : 0.0;
  }
  for (size_t v = 0; v < views.size(); ++v) run.view_rms_px.push_back(per_view.at<double>(v));
  return run;
}

}  // namespace

void IntrinsicsOptions::Validate() const {
  if (min_corners < 4) throw UsageError("min_corners must be >= 4 (a board pose needs 4)");
  if (min_views < 3) throw UsageError("min_views must be >= 3 (intrinsics need 3 board tilts)");
  if (!(outlier_view_factor > 1)) throw UsageError("outlier_view_factor must be > 1");
  if (grid_columns < 1 || grid_rows < 1) throw UsageError("the coverage grid needs >= 1 cell");
}

IntrinsicsSummary CalibrateIntrinsics(const Board& board, const std::string& camera_id,
                                      const std::string& source, int width, int height,
                                      const std::vector<IntrinsicsViewInput>& inputs,
                                      const IntrinsicsOptions& options) {
  options.Validate();
  IntrinsicsSummary summary;
  summary.camera_id = camera_id;
  summary.width = width;
  summary.height = height;
  summary.distortion = options.distortion;
  summary.images = static_cast<int>(inputs.size());
  summary.grid_columns = options.grid_columns;
  summary.grid_rows = options.grid_rows;

  std::vector<int> candidates;  // indices of detected views
  for (size_t i = 0; i < inputs.size(); ++i) {
    IntrinsicsViewResult result;
    result.name = inputs[i].name;
    result.corners = static_cast<int>(inputs[i].view.corner_ids.size());
    if (inputs[i].detected) {
      candidates.push_back(static_cast<int>(i));
    } else {
      result.rejected_why = inputs[i].rejected_why;
    }
    summary.views.push_back(result);
  }
  if (candidates.empty()) {
    std::string why = inputs.empty() ? "no images" : summary.views[0].rejected_why;
    throw InputError(source, "camera " + camera_id,
                     "the board was found in none of its " + std::to_string(inputs.size()) +
                         " images (first image: " + why + ")",
                     "check the board file (corner counts, dictionary) against the printed "
                     "board, and that the images show it sharp and well lit");
  }
  auto require_views = [&](size_t count, const std::string& when) {
    if (static_cast<int>(count) < options.min_views) {
      throw InputError(source, "camera " + camera_id,
                       "only " + std::to_string(count) + " of " + std::to_string(inputs.size()) +
                           " images show the board" + when + "; intrinsics need at least " +
                           std::to_string(options.min_views),
                       "take 10-20 images with the board tilted in different directions, "
                       "reaching into the image corners");
    }
  };
  require_views(candidates.size(), "");

  auto calibrate = [&](const std::vector<int>& used) {
    std::vector<const BoardView*> views;
    for (int i : used) views.push_back(&inputs[i].view);
    return RunOpenCv(board, width, height, views, options);
  };
  CalibrationRun run = calibrate(candidates);
  // One round of outlier views: a blurred or misdetected image spoils the fit.
  const double limit = std::max(options.outlier_view_factor * Median(run.view_rms_px, 0.0),
                                options.min_outlier_view_rms_px);
  std::vector<int> kept;
  for (size_t v = 0; v < candidates.size(); ++v) {
    if (run.view_rms_px[v] <= limit) {
      kept.push_back(candidates[v]);
    } else {
      IntrinsicsViewResult& result = summary.views[candidates[v]];
      result.rms_px = run.view_rms_px[v];
      result.rejected_why = "reprojection RMS " + Fixed(run.view_rms_px[v], 2) +
                            " px, over the limit " + Fixed(limit, 2) +
                            " px (3x the median view's): blurred or misdetected?";
    }
  }
  if (kept.size() != candidates.size()) {
    require_views(kept.size(), " well enough");
    run = calibrate(kept);
  }
  summary.intrinsics = run.intrinsics;
  summary.standard_deviations = run.standard_deviations;
  summary.rms_px = run.rms_px;
  summary.views_used = static_cast<int>(kept.size());
  summary.grid.assign(options.grid_columns * options.grid_rows, 0);
  for (size_t v = 0; v < kept.size(); ++v) {
    IntrinsicsViewResult& result = summary.views[kept[v]];
    result.used = true;
    result.rms_px = run.view_rms_px[v];
    summary.corners_used += result.corners;
    for (const Eigen::Vector2d& p : inputs[kept[v]].view.pixels) {
      const int gx = std::clamp(static_cast<int>((p.x() + 0.5) / width * options.grid_columns), 0,
                                options.grid_columns - 1);
      const int gy = std::clamp(static_cast<int>((p.y() + 0.5) / height * options.grid_rows), 0,
                                options.grid_rows - 1);
      ++summary.grid[gy * options.grid_columns + gx];
    }
  }
  summary.coverage = static_cast<double>(std::count_if(summary.grid.begin(), summary.grid.end(),
                                                       [](int n) { return n > 0; })) /
                     summary.grid.size();
  std::vector<int> order = kept;
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return summary.views[a].rms_px > summary.views[b].rms_px; });
  order.resize(std::min<size_t>(order.size(), options.worst_views_reported));
  summary.worst_views = order;

  const std::string who = "camera " + camera_id + ": ";
  if (summary.views_used < options.recommended_views) {
    summary.warnings.push_back(who + "only " + std::to_string(summary.views_used) +
                               " views used; 10-20 views at different tilts give stable "
                               "distortion");
  }
  if (summary.coverage < options.min_coverage) {
    summary.warnings.push_back(
        who + "the board's corners cover " + Fixed(100 * summary.coverage, 0) +
        " % of the image; show it near the edges and corners too, where the distortion is "
        "strongest (the model is extrapolated there)");
  }
  const double focal_sd = std::max(summary.standard_deviations[0] / summary.intrinsics.fx,
                                   summary.standard_deviations[1] / summary.intrinsics.fy);
  if (focal_sd > 0.005) {
    summary.warnings.push_back(who + "the focal length is uncertain (SD " +
                               Fixed(100 * focal_sd, 2) +
                               " %): tilt the board more (30-60 degrees) in some views");
  }
  return summary;
}

std::string IntrinsicsSummary::Report() const {
  std::ostringstream out;
  const CameraIntrinsics& k = intrinsics;
  const auto& sd = standard_deviations;
  out << "camera " << camera_id << " (" << width << "x" << height << "): " << views_used << " of "
      << images << " images used, " << corners_used << " corners, RMS " << Fixed(rms_px, 3)
      << " px, coverage " << Fixed(100 * coverage, 0) << " %\n";
  out << "  fx " << Fixed(k.fx, 2) << " +- " << Fixed(sd[0], 2) << "  fy " << Fixed(k.fy, 2)
      << " +- " << Fixed(sd[1], 2) << "  cx " << Fixed(k.cx, 2) << " +- " << Fixed(sd[2], 2)
      << "  cy " << Fixed(k.cy, 2) << " +- " << Fixed(sd[3], 2) << " px\n";
  out << "  distortion (" << ModelName(distortion) << "): k1 " << Fixed(k.k1, 5) << " +- "
      << Fixed(sd[4], 5) << "  k2 " << Fixed(k.k2, 5) << " +- " << Fixed(sd[5], 5) << "  p1 "
      << Fixed(k.p1, 5) << " +- " << Fixed(sd[6], 5) << "  p2 " << Fixed(k.p2, 5) << " +- "
      << Fixed(sd[7], 5) << "  k3 " << Fixed(k.k3, 5) << " +- " << Fixed(sd[8], 5) << "\n";
  if (!worst_views.empty()) {
    out << "  worst views:";
    for (int i : worst_views)
      out << " " << views[i].name << " (" << Fixed(views[i].rms_px, 3) << " px)";
    out << "\n";
  }
  for (const IntrinsicsViewResult& view : views) {
    if (!view.used) out << "  rejected " << view.name << ": " << view.rejected_why << "\n";
  }
  for (const std::string& warning : warnings) out << "  warning: " << warning << "\n";
  return out.str();
}

std::string IntrinsicsSummary::Json() const {
  const Eigen::Matrix<double, 9, 1> values = intrinsics.ToVector();
  const char* names[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  JsonObject intrinsics_json, deviations_json;
  for (int i = 0; i < 9; ++i) {
    intrinsics_json.Add(names[i], values[i], 10);
    deviations_json.Add(names[i], standard_deviations[i], 10);
  }
  std::vector<std::string> grid_json, view_json;
  for (int count : grid) grid_json.push_back(std::to_string(count));
  for (const IntrinsicsViewResult& v : views) {
    JsonObject view;
    view.Add("name", v.name).Add("corners", v.corners).AddBool("used", v.used);
    view.Add("rms_px", v.rms_px, 10);
    if (!v.used) view.Add("rejected", v.rejected_why);
    view_json.push_back(view.str());
  }
  JsonObject json;
  json.Add("id", camera_id).Add("width", width).Add("height", height);
  json.Add("distortion_model", distortion == DistortionModel::kK3 ? "k3" : "k1k2");
  json.Add("images", images).Add("views_used", views_used).Add("corners_used", corners_used);
  json.Add("rms_px", rms_px, 10).Add("coverage", coverage, 10);
  json.AddJson("intrinsics", intrinsics_json.str());
  json.AddJson("standard_deviations", deviations_json.str());
  json.Add("grid_columns", grid_columns).Add("grid_rows", grid_rows);
  json.AddJson("grid", JsonArray(grid_json)).AddJson("views", JsonArray(view_json));
  json.AddJson("warnings", JsonStringArray(warnings));
  return json.str();
}

}  // namespace mc
