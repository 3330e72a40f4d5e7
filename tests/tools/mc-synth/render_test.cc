#include "tools/mc-synth/render.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace mc {
namespace {

// The intensity-weighted centre of all pixels of an image (no threshold).
template <typename Pixel>
Eigen::Vector2d WeightedCentre(const std::vector<Pixel>& image, int width, int height) {
  double sum = 0, sx = 0, sy = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double w = image[static_cast<size_t>(y) * width + x];
      sum += w;
      sx += w * x;
      sy += w * y;
    }
  }
  return Eigen::Vector2d(sx / sum, sy / sum);
}

TEST(Renderer, NoiseFreeBlobCentresMatchTheTruth) {
  const int width = 96, height = 80;
  RenderOptions options;
  options.noise_dn = 0;
  Renderer renderer(width, height, options);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> position(30, 50), radius(2.0, 5.0);
  std::vector<uint8_t> image(width * height);
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    RenderBlob blob{Eigen::Vector2d(position(rng), position(rng)), radius(rng)};
    renderer.Render({blob}, trial, image.data());
    worst = std::max(worst, (WeightedCentre(image, width, height) - blob.pixel).norm());
  }
  // 8-bit rounding of the profile is the only error left.
  EXPECT_LT(worst, 0.01);
}

TEST(Renderer, SixteenBitBlobsAreEvenCloser) {
  const int width = 64, height = 64;
  RenderOptions options;
  options.noise_dn = 0;
  options.bit_depth = 16;
  Renderer renderer(width, height, options);
  std::vector<uint16_t> image(width * height);
  RenderBlob blob{Eigen::Vector2d(31.37, 29.81), 3.0};
  renderer.Render({blob}, 1, image.data());
  EXPECT_LT((WeightedCentre(image, width, height) - blob.pixel).norm(), 1e-3);
}

TEST(Renderer, OnlyPixelsNearBlobsAreLitAndTheScratchIsCleared) {
  const int width = 200, height = 100;
  RenderOptions options;
  options.noise_dn = 2;
  Renderer renderer(width, height, options);
  std::vector<uint8_t> image(width * height, 77);
  renderer.Render({RenderBlob{Eigen::Vector2d(20, 20), 3}}, 1, image.data());
  int lit_far = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if ((Eigen::Vector2d(x, y) - Eigen::Vector2d(20, 20)).norm() > 15 && image[y * width + x]) {
        ++lit_far;
      }
    }
  }
  EXPECT_EQ(lit_far, 0);
  // A second render elsewhere must not keep anything of the first.
  renderer.Render({RenderBlob{Eigen::Vector2d(150, 60), 3}}, 2, image.data());
  EXPECT_EQ(image[20 * width + 20], 0);
  EXPECT_GT(image[60 * width + 150], 100);
}

TEST(Renderer, SaturatesAtTheSensorMaximum) {
  RenderOptions options;
  options.noise_dn = 0;
  options.peak_dn = 1000;
  Renderer renderer(32, 32, options);
  std::vector<uint8_t> image(32 * 32);
  renderer.Render({RenderBlob{Eigen::Vector2d(16, 16), 3}}, 1, image.data());
  EXPECT_EQ(image[16 * 32 + 16], 255);
}

TEST(Renderer, NoiseIsSeeded) {
  RenderOptions options;
  Renderer renderer(40, 40, options);
  std::vector<uint8_t> a(1600), b(1600), c(1600);
  const std::vector<RenderBlob> blobs = {RenderBlob{Eigen::Vector2d(20, 20), 2.5}};
  renderer.Render(blobs, 5, a.data());
  renderer.Render(blobs, 5, b.data());
  renderer.Render(blobs, 6, c.data());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

}  // namespace
}  // namespace mc
