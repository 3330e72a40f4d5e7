#include "tools/mc-calibrate/initial_poses.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <string>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/statistics.h"

namespace mc {
namespace {

// Sightings of one frame: [begin, end) of the sorted list.
struct FrameSpan {
  const WandSighting* begin;
  const WandSighting* end;
};

std::vector<FrameSpan> GroupByFrame(const std::vector<WandSighting>& sightings) {
  std::vector<FrameSpan> frames;
  size_t i = 0;
  while (i < sightings.size()) {
    size_t j = i;
    while (j < sightings.size() && sightings[j].frame == sightings[i].frame) ++j;
    frames.push_back({sightings.data() + i, sightings.data() + j});
    i = j;
  }
  return frames;
}

const WandSighting* FindCamera(const FrameSpan& frame, int camera) {
  for (const WandSighting* s = frame.begin; s != frame.end; ++s) {
    if (s->camera == camera) return s;
  }
  return nullptr;
}

bool Normalized(const Camera& camera, const Eigen::Vector2d& pixel, cv::Point2d* out) {
  const CameraIntrinsics& k = camera.intrinsics;
  const Eigen::Vector2d distorted((pixel.x() - k.cx) / k.fx, (pixel.y() - k.cy) / k.fy);
  Eigen::Vector2d normalized;
  if (!Undistort(k, distorted, &normalized)) return false;
  *out = cv::Point2d(normalized.x(), normalized.y());
  return true;
}

double MeanFocal(const Camera& camera) {
  return 0.5 * (camera.intrinsics.fx + camera.intrinsics.fy);
}

Rigid3d WorldFromCamera(const cv::Mat& rotation_camera_from_world,
                        const cv::Mat& translation_camera_from_world) {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(rotation_camera_from_world, r);
  cv::cv2eigen(translation_camera_from_world, t);
  return Rigid3d(r, t).Inverse();
}

std::string CameraList(const std::vector<Camera>& cameras, const std::vector<int>& indices) {
  std::string out;
  for (int c : indices) out += (out.empty() ? "" : ", ") + cameras[c].id;
  return out;
}

void CheckSpread(double ratio, const InitialPosesOptions& options, const std::string& trial_name) {
  if (ratio >= options.min_planarity_ratio) return;
  char text[96];
  std::snprintf(text, sizeof(text), "%.3g, at least %.3g needed", ratio,
                options.min_planarity_ratio);
  throw InputError(trial_name, "",
                   std::string("the wand wave is degenerate: its markers lie nearly on one "
                               "plane (smallest / largest spread ") +
                       text + ")",
                   "wave the wand through the whole volume, at several heights and "
                   "directions, not only in one plane");
}

// The points a sighting gives the initial geometry: the wand's markers, or,
// for a two-marker wand (ends not matched yet), the midpoint of its blobs.
int GeometryPoints(const Wand& wand, const WandSighting& s, std::array<Eigen::Vector2d, 3>* out) {
  if (wand.marker_count == 2) {
    (*out)[0] = 0.5 * (s.pixel[0] + s.pixel[1]);
    return 1;
  }
  *out = s.pixel;
  return 3;
}

// Triangulates the geometry points of one frame from its placed cameras.
int TriangulateGeometryPoints(const Wand& wand, const std::vector<Camera>& cameras,
                              const std::vector<uint8_t>& placed, const FrameSpan& frame,
                              std::array<Eigen::Vector3d, 3>* points) {
  if (wand.marker_count != 2) {
    return TriangulateWandFrame(cameras, placed, frame.begin, frame.end, 3, points) ? 3 : 0;
  }
  std::vector<WandSighting> midpoints(frame.begin, frame.end);
  for (WandSighting& m : midpoints) m.pixel[0] = 0.5 * (m.pixel[0] + m.pixel[1]);
  return TriangulateWandFrame(cameras, placed, midpoints.data(),
                              midpoints.data() + midpoints.size(), 1, points)
             ? 1
             : 0;
}

// Two-marker wands: the summed reprojection error (px) of both ends
// triangulated from the `matched` sightings and `candidate` (in its pixel
// order), over all of them; infinite where they do not triangulate.
double EndMatchCost(const std::vector<Camera>& cameras,
                    const std::vector<const WandSighting*>& matched,
                    const WandSighting& candidate) {
  double cost = 0;
  std::vector<Ray> rays;
  for (int k = 0; k < 2; ++k) {
    rays.clear();
    Ray ray;
    for (const WandSighting* s : matched) {
      if (PixelToRay(cameras[s->camera], s->pixel[k], &ray)) rays.push_back(ray);
    }
    if (!PixelToRay(cameras[candidate.camera], candidate.pixel[k], &ray)) return INFINITY;
    rays.push_back(ray);
    Eigen::Vector3d point;
    if (rays.size() < 2 || !IntersectRays(rays.data(), static_cast<int>(rays.size()), &point))
      return INFINITY;
    auto add = [&](const WandSighting& s) {
      Eigen::Vector2d pixel;
      cost +=
          ProjectToPixel(cameras[s.camera], point, &pixel) ? (pixel - s.pixel[k]).norm() : INFINITY;
    };
    for (const WandSighting* s : matched) add(*s);
    add(candidate);
  }
  return cost;
}

// Matches `candidate`'s ends to `matched`'s (swapping its pixels if that fits
// better); false when neither match is clearly better.
bool MatchEnds(const std::vector<Camera>& cameras, const std::vector<const WandSighting*>& matched,
               const EndOrderingOptions& options, WandSighting* candidate) {
  WandSighting swapped = *candidate;
  std::swap(swapped.pixel[0], swapped.pixel[1]);
  swapped.pixel[2] = swapped.pixel[1];
  const double keep = EndMatchCost(cameras, matched, *candidate);
  const double swap = EndMatchCost(cameras, matched, swapped);
  const double better = std::min(keep, swap), worse = std::max(keep, swap);
  if (!std::isfinite(better) || worse <= options.min_ratio * better + options.min_margin_px)
    return false;
  if (swap < keep) *candidate = swapped;
  return true;
}

}  // namespace

std::vector<int64_t> OrderTwoMarkerEnds(const std::vector<Camera>& cameras,
                                        const std::vector<int>& order,
                                        const EndOrderingOptions& options,
                                        std::vector<WandSighting>* sightings) {
  std::vector<int> rank(cameras.size(), static_cast<int>(cameras.size()));
  for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int>(i);
  std::vector<int64_t> dropped(cameras.size(), 0);
  std::vector<uint8_t> keep(sightings->size(), 1);
  std::vector<size_t> in_frame;
  std::vector<const WandSighting*> matched;
  size_t i = 0;
  while (i < sightings->size()) {
    size_t j = i;
    while (j < sightings->size() && (*sightings)[j].frame == (*sightings)[i].frame) ++j;
    in_frame.clear();
    for (size_t s = i; s < j; ++s) in_frame.push_back(s);
    std::sort(in_frame.begin(), in_frame.end(), [&](size_t a, size_t b) {
      return rank[(*sightings)[a].camera] < rank[(*sightings)[b].camera];
    });
    matched.clear();
    matched.push_back(&(*sightings)[in_frame[0]]);
    for (size_t n = 1; n < in_frame.size(); ++n) {
      WandSighting& candidate = (*sightings)[in_frame[n]];
      if (MatchEnds(cameras, matched, options, &candidate)) {
        matched.push_back(&candidate);
      } else {
        keep[in_frame[n]] = 0;
        ++dropped[candidate.camera];
      }
    }
    // A frame seen by one camera only says nothing about the geometry.
    if (matched.size() < 2) keep[in_frame[0]] = 0;
    i = j;
  }
  size_t out = 0;
  for (size_t s = 0; s < sightings->size(); ++s) {
    if (keep[s]) (*sightings)[out++] = (*sightings)[s];
  }
  sightings->resize(out);
  return dropped;
}

double SpreadRatio(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) return 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : points) covariance += (p - mean) * (p - mean).transpose();
  const Eigen::Vector3d eigenvalues =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvalues();
  if (!(eigenvalues[2] > 0)) return 0;
  return std::sqrt(std::max(0.0, eigenvalues[0]) / eigenvalues[2]);
}

bool TriangulateWandFrame(const std::vector<Camera>& cameras, const std::vector<uint8_t>& placed,
                          const WandSighting* first, const WandSighting* end, int marker_count,
                          std::array<Eigen::Vector3d, 3>* markers) {
  std::vector<Ray> rays;
  for (int k = 0; k < marker_count; ++k) {
    rays.clear();
    for (const WandSighting* s = first; s != end; ++s) {
      if (!placed[s->camera]) continue;
      Ray ray;
      if (PixelToRay(cameras[s->camera], s->pixel[k], &ray)) rays.push_back(ray);
    }
    if (rays.size() < 2) return false;
    if (!IntersectRays(rays.data(), static_cast<int>(rays.size()), &(*markers)[k])) return false;
  }
  return true;
}

void EstimateInitialPoses(const Wand& wand, const std::vector<WandSighting>& sightings,
                          const InitialPosesOptions& options, const std::string& trial_name,
                          std::vector<Camera>* cameras, InitialPosesSummary* summary) {
  const int C = static_cast<int>(cameras->size());
  const std::vector<FrameSpan> frames = GroupByFrame(sightings);
  InitialPosesSummary local;

  // The pair that shares the most wand frames.
  Eigen::MatrixXi shared = Eigen::MatrixXi::Zero(C, C);
  for (const FrameSpan& frame : frames) {
    for (const WandSighting* a = frame.begin; a != frame.end; ++a) {
      for (const WandSighting* b = a + 1; b != frame.end; ++b) ++shared(a->camera, b->camera);
    }
  }
  int best_a = -1, best_b = -1, best_count = 0;
  for (int a = 0; a < C; ++a) {
    for (int b = a + 1; b < C; ++b) {
      if (shared(a, b) > best_count) {
        best_count = shared(a, b);
        best_a = a;
        best_b = b;
      }
    }
  }
  if (best_count < options.min_shared_frames) {
    throw InputError(trial_name, "",
                     "no two cameras saw the wand together in " +
                         std::to_string(options.min_shared_frames) +
                         " frames (best: " + std::to_string(best_count) + ")",
                     "wave the wand where several cameras see it at once");
  }

  // Relative pose of the pair from the essential matrix.
  std::vector<cv::Point2d> points_a, points_b;
  std::vector<const FrameSpan*> pair_frames;
  for (const FrameSpan& frame : frames) {
    const WandSighting* a = FindCamera(frame, best_a);
    const WandSighting* b = FindCamera(frame, best_b);
    if (!a || !b) continue;
    std::array<Eigen::Vector2d, 3> pa, pb;
    const int n = GeometryPoints(wand, *a, &pa);
    GeometryPoints(wand, *b, &pb);
    for (int k = 0; k < n; ++k) {
      cv::Point2d na, nb;
      if (!Normalized((*cameras)[best_a], pa[k], &na) ||
          !Normalized((*cameras)[best_b], pb[k], &nb))
        continue;
      points_a.push_back(na);
      points_b.push_back(nb);
    }
    pair_frames.push_back(&frame);
  }
  const double threshold = options.ransac_threshold_px /
                           std::max(MeanFocal((*cameras)[best_a]), MeanFocal((*cameras)[best_b]));
  cv::Mat inlier_mask;
  const cv::Mat essential = cv::findEssentialMat(points_a, points_b, 1.0, cv::Point2d(0, 0),
                                                 cv::RANSAC, 0.9999, threshold, inlier_mask);
  if (essential.rows != 3 || essential.cols != 3) {
    throw InputError(trial_name,
                     "cameras " + (*cameras)[best_a].id + " and " + (*cameras)[best_b].id,
                     "no essential matrix fits their wand sightings",
                     "check that the wand in the trial matches the wand file, and that the "
                     "wave was not on one plane");
  }
  cv::Mat rotation, translation;
  cv::recoverPose(essential, points_a, points_b, rotation, translation, 1.0, cv::Point2d(0, 0),
                  inlier_mask);
  std::vector<uint8_t> placed(C, 0);
  (*cameras)[best_a].world_from_camera = Rigid3d();
  (*cameras)[best_b].world_from_camera = WorldFromCamera(rotation, translation);
  placed[best_a] = placed[best_b] = 1;

  // Scale: the triangulated wands get their known length.
  std::vector<double> lengths;
  std::vector<Eigen::Vector3d> pair_points;
  const int last = wand.last_marker();
  for (const FrameSpan* frame : pair_frames) {
    std::array<Eigen::Vector3d, 3> markers;
    std::array<WandSighting, 2> pair = {*FindCamera(*frame, best_a), *FindCamera(*frame, best_b)};
    if (wand.marker_count == 2 && !MatchEnds(*cameras, {&pair[0]}, EndOrderingOptions(), &pair[1]))
      continue;
    if (!TriangulateWandFrame(*cameras, placed, pair.data(), pair.data() + 2, wand.marker_count,
                              &markers))
      continue;
    lengths.push_back((markers[last] - markers[0]).norm());
    for (int k = 0; k < wand.marker_count; ++k) pair_points.push_back(markers[k]);
  }
  if (lengths.size() < static_cast<size_t>(options.min_shared_frames)) {
    throw InputError(trial_name, "", "the wand could not be triangulated from the first pair",
                     "check the wand file and the initial intrinsics");
  }
  const double scale = wand.length_m() / MedianInPlace(std::span<double>(lengths));
  (*cameras)[best_b].world_from_camera.translation *= scale;
  CheckSpread(SpreadRatio(pair_points), options, trial_name);
  local.reference_camera = best_a;
  local.paired_camera = best_b;
  local.order = {best_a, best_b};

  // The other cameras by PnP, the best-connected first.
  while (static_cast<int>(local.order.size()) < C) {
    int best = -1;
    std::vector<cv::Point3d> best_object;
    std::vector<cv::Point2d> best_image;
    for (int c = 0; c < C; ++c) {
      if (placed[c]) continue;
      std::vector<cv::Point3d> object;
      std::vector<cv::Point2d> image;
      for (const FrameSpan& frame : frames) {
        const WandSighting* s = FindCamera(frame, c);
        if (!s) continue;
        std::array<Eigen::Vector3d, 3> markers;
        const int count = TriangulateGeometryPoints(wand, *cameras, placed, frame, &markers);
        std::array<Eigen::Vector2d, 3> pixels;
        GeometryPoints(wand, *s, &pixels);
        for (int k = 0; k < count; ++k) {
          cv::Point2d n;
          if (!Normalized((*cameras)[c], pixels[k], &n)) continue;
          object.emplace_back(markers[k].x(), markers[k].y(), markers[k].z());
          image.push_back(n);
        }
      }
      if (object.size() > best_object.size()) {
        best = c;
        best_object = std::move(object);
        best_image = std::move(image);
      }
    }
    const size_t points_per_frame = wand.marker_count == 2 ? 1 : 3;
    if (best < 0 ||
        best_object.size() < points_per_frame * static_cast<size_t>(options.min_shared_frames)) {
      std::vector<int> missing;
      for (int c = 0; c < C; ++c) {
        if (!placed[c]) missing.push_back(c);
      }
      throw InputError(trial_name, "cameras " + CameraList(*cameras, missing),
                       "these cameras saw the wand together with already placed cameras in "
                       "fewer than " +
                           std::to_string(options.min_shared_frames) + " frames",
                       "wave the wand where these cameras and their neighbours see it at once");
    }
    cv::Mat rvec, tvec;
    std::vector<int> inliers;
    const cv::Mat identity = cv::Mat::eye(3, 3, CV_64F);
    const bool ok =
        cv::solvePnPRansac(best_object, best_image, identity, cv::noArray(), rvec, tvec, false, 500,
                           options.ransac_threshold_px / MeanFocal((*cameras)[best]), 0.9999,
                           inliers, cv::SOLVEPNP_EPNP);
    if (!ok || inliers.size() < 6) {
      throw InputError(trial_name, "camera " + (*cameras)[best].id,
                       "its pose could not be found from the wand (PnP failed)",
                       "check the camera's initial intrinsics and that it sees the wand clearly");
    }
    cv::Mat rotation_matrix;
    cv::Rodrigues(rvec, rotation_matrix);
    (*cameras)[best].world_from_camera = WorldFromCamera(rotation_matrix, tvec);
    placed[best] = 1;
    local.order.push_back(best);
    MC_LOG(kDebug) << "placed camera " << (*cameras)[best].id << " from " << best_object.size()
                   << " wand markers (" << inliers.size() << " inliers)";
  }

  // The wave must fill a volume, or the cameras are not determined.
  std::vector<Eigen::Vector3d> all_points;
  for (const FrameSpan& frame : frames) {
    std::array<Eigen::Vector3d, 3> markers;
    const int count = TriangulateGeometryPoints(wand, *cameras, placed, frame, &markers);
    for (int k = 0; k < count; ++k) all_points.push_back(markers[k]);
  }
  local.wand_spread_ratio = SpreadRatio(all_points);
  CheckSpread(local.wand_spread_ratio, options, trial_name);
  if (summary) *summary = local;
}

}  // namespace mc
