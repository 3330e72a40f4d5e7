#include "tools/mc-centroid/threshold.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace mc {

BackgroundEstimator::BackgroundEstimator(int bit_depth)
    : histogram_(static_cast<size_t>(1) << std::clamp(bit_depth, 1, 16), 0) {}

void BackgroundEstimator::Add(const ImageView& image) {
  MC_CHECK(image.bytes_per_pixel == 1 || image.bytes_per_pixel == 2) << image.bytes_per_pixel;
  const ptrdiff_t stride = image.row_stride();
  const int top = static_cast<int>(histogram_.size()) - 1;
  for (int y = 2; y < image.height; y += 4) {
    if (image.bytes_per_pixel == 1) {
      const uint8_t* row = static_cast<const uint8_t*>(image.pixels) + y * stride;
      for (int x = 2; x < image.width; x += 4) ++histogram_[std::min<int>(row[x], top)];
    } else {
      const uint16_t* row = static_cast<const uint16_t*>(image.pixels) + y * stride;
      for (int x = 2; x < image.width; x += 4) ++histogram_[std::min<int>(row[x], top)];
    }
    samples_ += (image.width + 1) / 4;
  }
}

double BackgroundEstimator::Percentile(double fraction, size_t cap, int64_t total) const {
  const double target = fraction * static_cast<double>(total);
  double below = 0;
  for (size_t v = 0; v <= cap; ++v) {
    const double here = static_cast<double>(histogram_[v]);
    if (below + here >= target && here > 0) {
      return static_cast<double>(v) - 0.5 + (target - below) / here;
    }
    below += here;
  }
  return static_cast<double>(cap);
}

namespace {

// The inverse of the standard normal CDF (Acklam's rational approximation,
// relative error below 1.2e-9), for 0 < p < 1.
double InverseNormalCdf(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549671664334502e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - 0.02425) return -InverseNormalCdf(1 - p);
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

}  // namespace

void BackgroundEstimator::Estimate(double* background, double* noise_sd) const {
  *background = 0;
  *noise_sd = 0;
  if (samples_ == 0) return;
  // Sigma clipping: blob pixels above background + 6 SD are left out and the
  // noise measured again, until the cut stops moving.
  size_t cap = histogram_.size() - 1;
  int64_t total = samples_;
  for (int iteration = 0; iteration < 8; ++iteration) {
    // One and two SD above the mean of a normal distribution: both lie
    // above the zero that clips a dark sensor's noise. Where the noise spans
    // several DN, the fractions at or below two DN boundaries (v + ½, exact
    // for rounded normal noise) near them give the SD and mean through the
    // inverse normal CDF; else interpolated percentiles do.
    const double one = Percentile(0.841345, cap, total), two = Percentile(0.977250, cap, total);
    *noise_sd = std::max(0.0, two - one);
    *background = std::max(0.0, one - *noise_sd);
    const int64_t lo = std::lround(one - 0.5), hi = std::lround(two - 0.5);  // boundaries v + ½
    if (hi > lo && lo >= 0 && hi < static_cast<int64_t>(cap)) {
      int64_t below_lo = 0, below_hi = 0;
      for (int64_t v = 0; v <= hi; ++v) {
        if (v <= lo) below_lo += histogram_[v];
        below_hi += histogram_[v];
      }
      const double f_lo = static_cast<double>(below_lo) / total;
      const double f_hi = static_cast<double>(below_hi) / total;
      if (f_lo > 0.5 && f_hi < 1.0 && f_hi > f_lo) {
        const double z_lo = InverseNormalCdf(f_lo), z_hi = InverseNormalCdf(f_hi);
        *noise_sd = static_cast<double>(hi - lo) / (z_hi - z_lo);
        *background = std::max(0.0, lo + 0.5 - *noise_sd * z_lo);
      }
    }
    const size_t next = static_cast<size_t>(
        std::max(*background + 2.0, std::ceil(*background + 6.0 * *noise_sd) + 1.0));
    if (next >= cap) break;
    for (size_t v = next + 1; v <= cap; ++v) total -= histogram_[v];
    cap = next;
  }
  // Many blobs (or a bright corner) inflate the upper percentiles. The
  // fractions at or below the boundaries next to the -1 SD point and the
  // median (or, where over half the samples are 0, the first two boundaries)
  // stay inside the noise up to ~30 % of bright pixels; where they give a
  // smaller SD, they win. Not for mostly-zero images (a sparse recording, the
  // virtual studio's dark background): there the zeros are no noise.
  const double n = static_cast<double>(samples_);
  const double zeros = static_cast<double>(histogram_[0]) / n;
  if (zeros < 0.97725 && histogram_.size() > 2) {
    auto cdf = [&](size_t v) {  // fraction of samples <= v (below the boundary v + 1/2)
      int64_t below = 0;
      for (size_t k = 0; k <= v; ++k) below += histogram_[k];
      return std::clamp(static_cast<double>(below) / n, 0.5 / n, 1 - 0.5 / n);
    };
    size_t a = 0;
    while (a + 2 < histogram_.size() && cdf(a) < 0.158655) ++a;
    if (a > 0 && cdf(a - 1) > 0.02 && 0.158655 - cdf(a - 1) < cdf(a) - 0.158655) --a;
    size_t b = a + 1;
    while (b + 1 < histogram_.size() && cdf(b) < 0.5) ++b;
    const double fa = cdf(a), fb = cdf(b);
    if (fb > fa && fb < 1 - 0.5 / n) {
      const double za = InverseNormalCdf(fa), zb = InverseNormalCdf(fb);
      const double sd = static_cast<double>(b - a) / (zb - za);
      if (sd > 0 && sd < *noise_sd) {
        *noise_sd = sd;
        *background = std::max(0.0, b + 0.5 - sd * zb);
      }
    }
  }
  if (histogram_[0] == samples_) *noise_sd = 0;
}

int AutoThreshold(double background, double noise_sd, double sigmas, double min_contrast,
                  int max_value) {
  const double level = background + std::max(sigmas * noise_sd, min_contrast);
  return static_cast<int>(std::clamp(std::lround(level), 0L, static_cast<long>(max_value - 1)));
}

}  // namespace mc
