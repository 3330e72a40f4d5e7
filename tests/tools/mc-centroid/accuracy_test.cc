// Accuracy of the detector on images rendered by the virtual studio's
// renderer (pixel-integrated Gaussian blobs, sensor noise, quantisation),
// against the targets: RMS centroid error <= 0.02 px and |mean bias|
// <= 0.005 px for blobs of sigma 1-2.5 px with 2 DN noise; no false blobs
// from noise at the default threshold; merged pairs split from 1.5 radii
// apart. Each test prints its figures ("[ figures ]") for the README.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "tests/tools/mc-centroid/centroid_test_util.h"

namespace mc {
namespace {

using test::DetectAll;
using test::Nearest;

struct ErrorStats {
  int64_t blobs = 0, matched = 0, extra = 0, split = 0, fitted = 0;
  double sum_x = 0, sum_y = 0, sum_sq = 0;
  void Add(double ex, double ey) {
    ++matched;
    sum_x += ex;
    sum_y += ey;
    sum_sq += ex * ex + ey * ey;
  }
  double rms() const { return std::sqrt(sum_sq / matched); }
  double bias_x() const { return sum_x / matched; }
  double bias_y() const { return sum_y / matched; }
};

// Renders `images` images of a blob grid at one sigma and scores the
// detector with its default options and the automatic threshold.
ErrorStats ScoreGrid(double sigma, int images, bool noise_everywhere, double peak_dn, int bit_depth,
                     uint64_t seed) {
  RenderOptions render;
  render.noise_dn = 2.0;
  render.noise_everywhere = noise_everywhere;
  render.peak_dn = peak_dn;
  render.bit_depth = bit_depth;
  std::mt19937_64 rng(seed);
  ErrorStats stats;
  for (int i = 0; i < images; ++i) {
    // radius = 2 sigma: the renderer's sigma is 0.5 radius (at least 1 px).
    // 49 blobs per 1 MP image, as many as a 40-marker subject gives.
    const std::vector<RenderBlob> blobs = test::BlobGrid(1024, 1024, 128, 2 * sigma, &rng);
    const test::RenderedImage image = test::Render(1024, 1024, blobs, render, rng());
    const ThresholdLevel level = test::AutoLevel(image.View());
    DetectStats detect;
    const std::vector<Centroid> found = DetectAll(image.View(), level, {}, &detect);
    stats.blobs += static_cast<int64_t>(blobs.size());
    stats.split += detect.split_blobs;
    stats.fitted += detect.fitted;
    std::vector<int> used(found.size(), 0);
    for (const RenderBlob& blob : blobs) {
      double distance;
      const int k = Nearest(found, blob.pixel, &distance);
      if (k < 0 || distance > 1.0) continue;
      ++used[k];
      stats.Add(found[k].x - blob.pixel.x(), found[k].y - blob.pixel.y());
    }
    for (int u : used) stats.extra += u == 0;
  }
  return stats;
}

TEST(CentroidAccuracy, GaussianBlobsOfSigmaOneToTwoAndAHalfMeetTheTargets) {
  int seed = 11;
  for (double sigma : {1.0, 1.5, 2.0, 2.5}) {
    for (bool everywhere : {true, false}) {
      const ErrorStats s = ScoreGrid(sigma, 24, everywhere, 220, 8, seed++);
      std::printf(
          "[ figures ] sigma %.1f px, noise 2 DN %s: %lld blobs, detected %.3f %%, "
          "RMS %.4f px, bias %+.4f %+.4f px, extra %lld\n",
          sigma, everywhere ? "everywhere" : "near blobs", static_cast<long long>(s.blobs),
          100.0 * s.matched / s.blobs, s.rms(), s.bias_x(), s.bias_y(),
          static_cast<long long>(s.extra));
      EXPECT_EQ(s.matched, s.blobs) << "sigma " << sigma;
      EXPECT_EQ(s.extra, 0) << "sigma " << sigma;
      EXPECT_EQ(s.split, 0) << "sigma " << sigma << ": single blobs were split";
      EXPECT_EQ(s.fitted, 0) << "sigma " << sigma << ": whole blobs were fitted as cut";
      EXPECT_LE(s.rms(), 0.02) << "sigma " << sigma;
      EXPECT_LE(std::abs(s.bias_x()), 0.005) << "sigma " << sigma;
      EXPECT_LE(std::abs(s.bias_y()), 0.005) << "sigma " << sigma;
    }
  }
}

TEST(CentroidAccuracy, SixteenBitAndSaturatedBlobsStayAccurate) {
  // 16-bit images (the renderer scales intensities by 256) and blobs of
  // twice the sensor's range (flat, saturated tops).
  const ErrorStats wide = ScoreGrid(1.5, 8, true, 220, 16, 101);
  const ErrorStats saturated = ScoreGrid(1.5, 8, true, 500, 8, 102);
  std::printf("[ figures ] 16-bit sigma 1.5: RMS %.4f px, bias %+.4f %+.4f px\n", wide.rms(),
              wide.bias_x(), wide.bias_y());
  std::printf(
      "[ figures ] saturated (peak 500 DN of 255) sigma 1.5: RMS %.4f px, bias %+.4f %+.4f\n",
      saturated.rms(), saturated.bias_x(), saturated.bias_y());
  EXPECT_EQ(wide.matched, wide.blobs);
  EXPECT_LE(wide.rms(), 0.02);
  EXPECT_EQ(saturated.matched, saturated.blobs);
  EXPECT_EQ(saturated.split, 0);
  EXPECT_LE(saturated.rms(), 0.02);
  EXPECT_LE(std::abs(saturated.bias_x()), 0.005);
}

TEST(CentroidAccuracy, NoFalseBlobsFromNoiseAtTheDefaultThreshold) {
  // Pure sensor noise on every pixel, 2 DN: nothing may be found.
  RenderOptions render;
  render.noise_dn = 2.0;
  render.noise_everywhere = true;
  int64_t found = 0, components = 0;
  for (int i = 0; i < 12; ++i) {
    const test::RenderedImage image = test::Render(1024, 1024, {}, render, 500 + i);
    const ThresholdLevel level = test::AutoLevel(image.View());
    EXPECT_NEAR(level.noise_sd, 2.0, 0.2);
    EXPECT_NEAR(level.background, 0.0, 0.3);
    DetectStats stats;
    found += static_cast<int64_t>(DetectAll(image.View(), level, {}, &stats).size());
    components += stats.components;
  }
  std::printf(
      "[ figures ] 12 noise-only 1 MP images: %lld blobs, %lld components above the "
      "threshold\n",
      static_cast<long long>(found), static_cast<long long>(components));
  EXPECT_EQ(found, 0);
}

// Two blobs of radius r whose centres are d apart, at a random angle.
struct PairResult {
  int pairs = 0, split = 0;
  double max_error = 0, sum_sq = 0;
  int errors = 0;
};

PairResult ScorePairs(double radius, double separation_radii, int images, uint64_t seed) {
  RenderOptions render;
  render.noise_dn = 2.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(0, M_PI), offset(-0.5, 0.5);
  PairResult result;
  for (int i = 0; i < images; ++i) {
    // 36 pairs per 1 MP image (72 markers: a realistic density, which the
    // automatic threshold's background estimate relies on).
    std::vector<RenderBlob> blobs;
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> truth;
    for (int y = 128; y + 128 <= 1024; y += 128) {
      for (int x = 128; x + 128 <= 1024; x += 128) {
        const double a = angle(rng), d = separation_radii * radius;
        const Eigen::Vector2d c(x + offset(rng), y + offset(rng));
        const Eigen::Vector2d u(std::cos(a), std::sin(a));
        truth.push_back({c - 0.5 * d * u, c + 0.5 * d * u});
        blobs.push_back({truth.back().first, radius, 1.0});
        blobs.push_back({truth.back().second, radius, 1.0});
      }
    }
    const test::RenderedImage image = test::Render(1024, 1024, blobs, render, rng());
    const std::vector<Centroid> found = DetectAll(image.View(), test::AutoLevel(image.View()));
    for (const auto& [a, b] : truth) {
      ++result.pairs;
      double da, db;
      const int ka = Nearest(found, a, &da), kb = Nearest(found, b, &db);
      if (ka < 0 || kb < 0 || ka == kb || da > 1.0 || db > 1.0) continue;
      // Closer than two radii the two blobs share one connected component.
      const uint32_t both = found[ka].flags & found[kb].flags;
      if (separation_radii < 2.0 && !(both & kCentroidSplit)) continue;
      ++result.split;
      for (double e : {da, db}) {
        result.max_error = std::max(result.max_error, e);
        result.sum_sq += e * e;
        ++result.errors;
      }
    }
  }
  return result;
}

TEST(CentroidAccuracy, MergedPairsSplitFromOneAndAHalfRadiiApart) {
  // The renderer's blob of radius r is a Gaussian of sigma r / 2: at 1.5 r
  // the two blobs share one connected component with a shallow valley.
  uint64_t seed = 7;
  for (double radius : {2.0, 3.0, 4.0, 5.0}) {
    for (double separation : {1.5, 1.75, 2.0, 2.5}) {
      const PairResult r = ScorePairs(radius, separation, 3, seed++);
      const double rms = std::sqrt(r.sum_sq / std::max(1, r.errors));
      std::printf(
          "[ figures ] pairs r %.0f px at %.2f r: %d of %d split, RMS %.3f px, max %.3f px\n",
          radius, separation, r.split, r.pairs, rms, r.max_error);
      EXPECT_EQ(r.split, r.pairs) << "radius " << radius << ", " << separation << " radii";
      EXPECT_LE(rms, 0.05) << "radius " << radius << ", " << separation << " radii";
      EXPECT_LE(r.max_error, 0.25) << "radius " << radius << ", " << separation << " radii";
    }
  }
}

// Small markers (radius 1.3 px, sigma 1 px: 14 mm at 4 m in studio10) whose
// images merge without a valley between them; and single markers smeared
// into a streak by motion during the exposure, which must stay one.
struct SmallBlobResult {
  int n = 0, two = 0;
  double sum_sq = 0;
  int errors = 0;
};

SmallBlobResult ScoreSmall(double separation_px, bool streak, uint64_t seed) {
  RenderOptions render;
  render.noise_dn = 2.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(0, M_PI), offset(-0.5, 0.5);
  SmallBlobResult result;
  for (int i = 0; i < 150; ++i) {
    const double a = angle(rng);
    const Eigen::Vector2d c(32 + offset(rng), 32 + offset(rng)), u(std::cos(a), std::sin(a));
    std::vector<RenderBlob> blobs;
    const Eigen::Vector2d p1 = c - 0.5 * separation_px * u, p2 = c + 0.5 * separation_px * u;
    if (streak) {  // 9 exposures along the path, 1/9 of the light each
      for (int k = 0; k < 9; ++k)
        blobs.push_back({c + (k / 8.0 - 0.5) * separation_px * u, 1.3, 1.0 / 9});
    } else {
      blobs = {{p1, 1.3, 1.0}, {p2, 1.3, 1.0}};
    }
    const test::RenderedImage image = test::Render(64, 64, blobs, render, rng());
    const std::vector<Centroid> found = DetectAll(image.View(), ThresholdLevel{10, 0, 0});
    ++result.n;
    if (found.size() != 2) continue;
    ++result.two;
    for (const Eigen::Vector2d& p : {p1, p2}) {
      double e;
      Nearest(found, p, &e);
      result.sum_sq += e * e;
      ++result.errors;
    }
  }
  return result;
}

TEST(CentroidAccuracy, SmallMarkersSplitWithoutAValleyButStreaksStayOne) {
  uint64_t seed = 41;
  for (double d : {1.6, 1.95, 2.5}) {  // 1.95 px: 1.5 radii
    const SmallBlobResult r = ScoreSmall(d, false, seed++);
    const double rms = std::sqrt(r.sum_sq / std::max(1, r.errors));
    std::printf("[ figures ] sigma-1 pairs %.2f px apart: %d of %d split, RMS %.3f px\n", d, r.two,
                r.n, rms);
    EXPECT_EQ(r.two, r.n) << d;
    EXPECT_LT(rms, 0.05) << d;
  }
  for (double length : {0.5, 1.0, 2.0}) {
    const SmallBlobResult r = ScoreSmall(length, true, seed++);
    std::printf("[ figures ] sigma-1 streaks of %.1f px: %d of %d split\n", length, r.two, r.n);
    EXPECT_EQ(r.two, 0) << length;
  }
}

// Blobs cut by a straight occluder edge 0.3 to 0.6 radii from the centre
// (pixels beyond it dark), and blobs whose centre lies 0.5 to 2 px inside the
// image's left border: the weighted centre against the refit one.
struct CutResult {
  double weighted_rms = 0, fitted_rms = 0;
  int n = 0, fitted = 0, clipped_flags = 0;
};

CutResult ScoreCuts(bool border, double peak_dn, uint64_t seed) {
  RenderOptions render;
  render.noise_dn = 2.0;
  render.peak_dn = peak_dn;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), offset(-0.5, 0.5);
  CutResult result;
  double weighted_sq = 0, fitted_sq = 0;
  for (int i = 0; i < 60; ++i) {
    const double radius = 6.0 + (i % 3);  // sigma 3 to 4 px: a large, near marker
    const Eigen::Vector2d centre = border ? Eigen::Vector2d(0.5 + 0.5 * (i % 4), 64 + offset(rng))
                                          : Eigen::Vector2d(64 + offset(rng), 64 + offset(rng));
    test::RenderedImage image = test::Render(128, 128, {{centre, radius, 1.0}}, render, rng());
    if (!border) {
      const double a = angle(rng), cut = (0.3 + 0.1 * (i % 4)) * radius;
      const Eigen::Vector2d normal(std::cos(a), std::sin(a));
      for (int y = 0; y < 128; ++y) {
        for (int x = 0; x < 128; ++x) {
          if ((Eigen::Vector2d(x, y) - centre).dot(normal) > cut) image.bytes[y * 128 + x] = 0;
        }
      }
    }
    const ThresholdLevel level{10, 0, 2};
    DetectorOptions no_fit;
    no_fit.fit_partial = false;
    no_fit.split_merged = false;
    DetectStats stats;
    const std::vector<Centroid> plain = DetectAll(image.View(), level, no_fit);
    const std::vector<Centroid> found = DetectAll(image.View(), level, {}, &stats);
    if (plain.size() != 1 || found.size() != 1) {
      ADD_FAILURE() << "blob " << i << ": " << found.size() << " centroids";
      continue;
    }
    result.fitted += static_cast<int>(stats.fitted);
    result.clipped_flags += (found[0].flags & kCentroidClipped) != 0;
    weighted_sq += (Eigen::Vector2d(plain[0].x, plain[0].y) - centre).squaredNorm();
    fitted_sq += (Eigen::Vector2d(found[0].x, found[0].y) - centre).squaredNorm();
    ++result.n;
  }
  result.weighted_rms = std::sqrt(weighted_sq / result.n);
  result.fitted_rms = std::sqrt(fitted_sq / result.n);
  return result;
}

TEST(CentroidAccuracy, CutBlobsAreRefitFromTheirProfileOrTheirEdge) {
  // Unsaturated blobs: the Gaussian profile fitted to the pixels left
  // (occluded ones rejected); saturated ones (peak 1500 DN, a flat disc):
  // a circle fitted to the edge.
  for (double peak : {220.0, 1500.0}) {
    for (bool border : {false, true}) {
      const CutResult r = ScoreCuts(border, peak, peak > 255 ? 31 : 21);
      std::printf(
          "[ figures ] %s blobs cut by %s: weighted RMS %.3f px, refit RMS %.3f px "
          "(%d of %d refit)\n",
          peak > 255 ? "saturated" : "unsaturated", border ? "the border" : "an occluder",
          r.weighted_rms, r.fitted_rms, r.fitted, r.n);
      EXPECT_EQ(r.fitted, r.n);
      EXPECT_LT(r.fitted_rms, peak > 255 ? 0.25 : 0.05);
      EXPECT_LT(r.fitted_rms, 0.25 * r.weighted_rms);
      if (border) {
        EXPECT_EQ(r.clipped_flags, r.n);
      }
    }
  }
}

}  // namespace
}  // namespace mc
