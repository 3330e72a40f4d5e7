#pragma once

// The automatic threshold: the background level and noise of a camera from a
// sample of its images, and the threshold above them.

#include <cstdint>
#include <vector>

#include "tools/mc-centroid/detector.h"

namespace mc {

// Collects a histogram of a grid of pixels (every 4th pixel of every 4th
// row) of one camera's images. Markers cover well under 1 % of an image, so
// they barely move the median.
class BackgroundEstimator {
 public:
  explicit BackgroundEstimator(int bit_depth);
  void Add(const ImageView& image);
  int64_t samples() const { return samples_; }

  // For normal noise: noise_sd = P97.7 − P84.1 (the 2 and 1 SD points),
  // background = P84.1 − noise_sd. Only the upper part of the distribution
  // is used, since dark sensors clip the noise at 0. Percentiles interpolate
  // within a DN (a value v covers [v − ½, v + ½)). Bright pixels (blobs)
  // are clipped off iteratively above background + 6 noise_sd. Zeros when
  // nothing was added; noise_sd 0 when every sample is 0.
  void Estimate(double* background, double* noise_sd) const;

 private:
  double Percentile(double fraction, size_t cap, int64_t total) const;
  std::vector<int64_t> histogram_;
  int64_t samples_ = 0;
};

// threshold = round(background + max(sigmas · noise_sd, min_contrast)),
// at most max_value − 1 (a pixel at saturation is still foreground).
int AutoThreshold(double background, double noise_sd, double sigmas, double min_contrast,
                  int max_value);

}  // namespace mc
