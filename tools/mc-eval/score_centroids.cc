#include "tools/mc-eval/score_centroids.h"

#include <cmath>
#include <string>
#include <vector>

#include "core/util/error.h"

namespace mc {

CentroidScore ScoreCentroids(const CentroidsData& centroids, const TruthData& truth,
                             double gate_px) {
  MC_CHECK(gate_px > 0) << "gate_px " << gate_px;
  const int64_t frames = centroids.num_frames();
  RequireSameFrames(truth, frames);
  RequireTruthPart(!truth.projection_offsets.empty(), "/truth/projection_offsets",
                   "marker projections, which centroids are scored against",
                   "use a truth written by mc-synth with cameras");
  // The truth's camera for each of the file's cameras, by id.
  std::vector<int> truth_camera(centroids.num_cameras(), -1);
  for (int c = 0; c < centroids.num_cameras(); ++c) {
    for (int t = 0; t < truth.num_cameras(); ++t) {
      if (truth.camera_ids[t] == centroids.camera_ids[c]) truth_camera[c] = t;
    }
    if (truth_camera[c] < 0) {
      throw InputError("", "/camera_ids",
                       "camera '" + centroids.camera_ids[c] + "' is not among the truth's cameras",
                       "score a file against the truth of the same trial and rig");
    }
  }

  CentroidScore score;
  score.frames = frames;
  score.cameras = centroids.num_cameras();
  ErrorStats errors;
  double sum_x = 0, sum_y = 0, sum_xx = 0, sum_yy = 0;
  for (int64_t f = 0; f < frames; ++f) {
    for (int c = 0; c < centroids.num_cameras(); ++c) {
      if (centroids.Status(f, c) == FrameStatus::kMissing) {
        ++score.missing_camera_frames;
        continue;
      }
      ++score.camera_frames;
      const std::span<const Centroid> blobs = centroids.Range(f, c);
      const IndexRange range = truth.Projections(f, truth_camera[c]);
      std::vector<int64_t> visible;
      for (int64_t i = range.begin; i < range.end; ++i) {
        if (truth.projection_visible[i]) visible.push_back(i);
      }
      score.visible += static_cast<int64_t>(visible.size());
      score.centroids += static_cast<int64_t>(blobs.size());
      const std::vector<MatchPair> pairs = GreedyMatch(
          static_cast<int>(visible.size()), static_cast<int>(blobs.size()),
          [&](int a, int b) {
            return std::hypot(double{blobs[b].x} - truth.projection_x[visible[a]],
                              double{blobs[b].y} - truth.projection_y[visible[a]]);
          },
          gate_px);
      for (const MatchPair& pair : pairs) {
        errors.Add(pair.distance);
        const double dx = double{blobs[pair.b].x} - truth.projection_x[visible[pair.a]];
        const double dy = double{blobs[pair.b].y} - truth.projection_y[visible[pair.a]];
        sum_x += dx;
        sum_y += dy;
        sum_xx += dx * dx;
        sum_yy += dy * dy;
      }
      score.matched += static_cast<int64_t>(pairs.size());
      score.false_blobs += static_cast<int64_t>(blobs.size() - pairs.size());
    }
  }
  score.rms_px = errors.Rms();
  score.max_px = errors.Max();
  score.rms_x_px = std::sqrt(Ratio(sum_xx, static_cast<double>(score.matched)));
  score.rms_y_px = std::sqrt(Ratio(sum_yy, static_cast<double>(score.matched)));
  score.bias_x_px = Ratio(sum_x, static_cast<double>(score.matched));
  score.bias_y_px = Ratio(sum_y, static_cast<double>(score.matched));
  score.detection_rate =
      Ratio(static_cast<double>(score.matched), static_cast<double>(score.visible));
  score.false_blob_rate =
      Ratio(static_cast<double>(score.false_blobs), static_cast<double>(score.camera_frames));
  return score;
}

}  // namespace mc
