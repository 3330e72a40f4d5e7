#pragma once

// Helpers of the mc-centroid tests: rendered marker images with known
// centres (the virtual studio's renderer) and the detector run as
// RunCentroid runs it (automatic threshold from the image's background).

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "formats/stage/centroids_file.h"
#include "tools/mc-centroid/detector.h"
#include "tools/mc-centroid/threshold.h"
#include "tools/mc-synth/render.h"

namespace mc::test {

struct RenderedImage {
  int width = 0, height = 0;
  int bit_depth = 8;
  std::vector<uint8_t> bytes;
  std::vector<RenderBlob> blobs;  // the truth

  ImageView View() const {
    ImageView view;
    view.pixels = bytes.data();
    view.width = width;
    view.height = height;
    view.bytes_per_pixel = bit_depth > 8 ? 2 : 1;
    view.bit_depth = bit_depth;
    return view;
  }
};

inline RenderedImage Render(int width, int height, const std::vector<RenderBlob>& blobs,
                            const RenderOptions& options, uint64_t seed) {
  RenderedImage image;
  image.width = width;
  image.height = height;
  image.bit_depth = options.bit_depth;
  image.blobs = blobs;
  image.bytes.resize(static_cast<size_t>(width) * height * (options.bit_depth > 8 ? 2 : 1));
  Renderer renderer(width, height, options);
  renderer.Render(blobs, seed, image.bytes.data());
  return image;
}

// A grid of blobs `spacing` px apart with random sub-pixel centres.
inline std::vector<RenderBlob> BlobGrid(int width, int height, int spacing, double radius_px,
                                        std::mt19937_64* rng) {
  std::uniform_real_distribution<double> offset(-0.5, 0.5);
  std::vector<RenderBlob> blobs;
  for (int y = spacing; y + spacing <= height; y += spacing) {
    for (int x = spacing; x + spacing <= width; x += spacing) {
      blobs.push_back({Eigen::Vector2d(x + offset(*rng), y + offset(*rng)), radius_px, 1.0});
    }
  }
  return blobs;
}

// The threshold level RunCentroid would use for this image alone (default
// automatic threshold).
inline ThresholdLevel AutoLevel(const ImageView& image, double sigmas = 6.0,
                                double min_contrast_dn = 10.0) {
  BackgroundEstimator estimator(image.bit_depth);
  estimator.Add(image);
  ThresholdLevel level;
  estimator.Estimate(&level.background, &level.noise_sd);
  level.threshold =
      AutoThreshold(level.background, level.noise_sd, sigmas,
                    min_contrast_dn * std::ldexp(1.0, image.bit_depth - 8), image.max_value());
  return level;
}

inline std::vector<Centroid> DetectAll(const ImageView& image, const ThresholdLevel& level,
                                       const DetectorOptions& options = {},
                                       DetectStats* stats = nullptr,
                                       const PixelMask* mask = nullptr) {
  BlobDetector detector(options);
  std::vector<Centroid> out;
  DetectStats local;
  detector.Detect(image, level, mask, &out, stats ? stats : &local);
  return out;
}

// The centroid nearest to `where` and its distance (infinity when none).
inline int Nearest(const std::vector<Centroid>& centroids, const Eigen::Vector2d& where,
                   double* distance) {
  int best = -1;
  *distance = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < centroids.size(); ++i) {
    const double d = std::hypot(centroids[i].x - where.x(), centroids[i].y - where.y());
    if (d < *distance) {
      *distance = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

}  // namespace mc::test
