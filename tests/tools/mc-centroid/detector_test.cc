// The blob detector on hand-made images: exact moments, 8-connectivity,
// runs across the SIMD blocks, strides, 16-bit images, flags, masks, filters,
// and agreement with a plain flood fill on random images.

#include "tools/mc-centroid/detector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "tests/support/expect_error.h"
#include "tools/mc-centroid/mask.h"

namespace mc {
namespace {

template <typename Pixel>
struct Image {
  int width, height, stride;
  int bit_depth;
  std::vector<Pixel> pixels;
  Image(int w, int h, int bits = sizeof(Pixel) == 1 ? 8 : 16, int s = 0)
      : width(w),
        height(h),
        stride(s > 0 ? s : w),
        bit_depth(bits),
        pixels(static_cast<size_t>(stride) * h, 0) {}
  Pixel& at(int x, int y) { return pixels[static_cast<size_t>(y) * stride + x]; }
  ImageView View() const {
    return {pixels.data(), width, height, static_cast<int>(sizeof(Pixel)), bit_depth, stride};
  }
};

DetectorOptions Plain() {  // every blob, no second looks
  DetectorOptions options;
  options.min_area = 1;
  options.split_merged = false;
  options.fit_partial = false;
  return options;
}

std::vector<Centroid> Detect(const ImageView& image, int threshold,
                             const DetectorOptions& options = Plain(),
                             const PixelMask* mask = nullptr, DetectStats* stats = nullptr) {
  BlobDetector detector(options);
  std::vector<Centroid> out;
  DetectStats local;
  detector.Detect(image, ThresholdLevel{threshold, 0, 0}, mask, &out, stats ? stats : &local);
  return out;
}

TEST(BlobDetector, WeightsPixelsByTheirValueAboveTheThreshold) {
  Image<uint8_t> image(40, 30);
  image.at(10, 5) = 30;  // w = 20
  image.at(11, 5) = 20;  // w = 10
  image.at(10, 6) = 15;  // w = 5
  image.at(11, 6) = 10;  // at the threshold: background
  const std::vector<Centroid> found = Detect(image.View(), 10);
  ASSERT_EQ(found.size(), 1u);
  const Centroid& c = found[0];
  EXPECT_FLOAT_EQ(c.x, (20 * 10 + 10 * 11 + 5 * 10) / 35.0f);
  EXPECT_FLOAT_EQ(c.y, (20 * 5 + 10 * 5 + 5 * 6) / 35.0f);
  EXPECT_EQ(c.area, 3);
  EXPECT_EQ(c.peak, 30);
  EXPECT_EQ(c.sum_intensity, 35);
  EXPECT_FLOAT_EQ(c.radius, static_cast<float>(std::sqrt(3 / M_PI)));
  EXPECT_EQ(c.flags, 0u);
}

TEST(BlobDetector, ASinglePixelIsAtItsCentreAndRound) {
  Image<uint8_t> image(17, 9);
  image.at(16, 8) = 200;  // bottom-right corner
  const std::vector<Centroid> found = Detect(image.View(), 10);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].x, 16.0f);
  EXPECT_EQ(found[0].y, 8.0f);
  EXPECT_EQ(found[0].roundness, 1.0f);
  EXPECT_EQ(found[0].flags, kCentroidClipped);
}

TEST(BlobDetector, ConnectsDiagonalNeighboursAndKeepsRasterOrder) {
  Image<uint8_t> image(50, 20);
  // A diagonal line (one blob) and, to its left but lower, a lone pixel.
  for (int k = 0; k < 5; ++k) image.at(20 + k, 2 + k) = 100;
  image.at(3, 10) = 100;
  // A "V": two arms that only meet at the bottom row (merged late).
  for (int k = 0; k < 4; ++k) {
    image.at(30 + k, 10 + k) = 50;
    image.at(38 - k, 10 + k) = 50;
  }
  image.at(34, 14) = 50;
  const std::vector<Centroid> found = Detect(image.View(), 10);
  ASSERT_EQ(found.size(), 3u);
  EXPECT_FLOAT_EQ(found[0].x, 22.0f);  // the diagonal, first pixel at row 2
  EXPECT_EQ(found[0].area, 5);
  EXPECT_FLOAT_EQ(found[1].x, 3.0f);   // the lone pixel, row 10 column 3
  EXPECT_FLOAT_EQ(found[2].x, 34.0f);  // the V, row 10 column 30
  EXPECT_EQ(found[2].area, 9);
  EXPECT_LT(found[0].roundness, 0.01);  // a line
}

TEST(BlobDetector, FindsRunsAcrossSimdBlocksAndRowEnds) {
  // Width 203: neither 16 nor 64 divides it; runs start and end on every
  // offset around the 16- and 64-byte blocks and at the row's end.
  Image<uint8_t> image(203, 12);
  for (int x : {0, 15, 16, 63, 64, 127, 200}) image.at(x, 3) = 90;
  for (int x = 60; x < 70; ++x) image.at(x, 6) = 90;
  for (int x = 190; x < 203; ++x) image.at(x, 9) = 90;
  const std::vector<Centroid> found = Detect(image.View(), 89);
  // Row 3: {0}, {15, 16}, {63, 64}, {127}, {200}; row 6; row 9.
  ASSERT_EQ(found.size(), 7u);
  EXPECT_FLOAT_EQ(found[1].x, 15.5f);
  EXPECT_FLOAT_EQ(found[2].x, 63.5f);
  EXPECT_FLOAT_EQ(found[5].x, 64.5f);
  EXPECT_EQ(found[5].area, 10);
  EXPECT_FLOAT_EQ(found[6].x, 196.0f);
  EXPECT_TRUE(found[6].flags & kCentroidClipped);  // reaches x = 202
  EXPECT_EQ(Detect(image.View(), 90).size(), 0u);  // I > T, not >=
}

TEST(BlobDetector, HonoursTheRowStride) {
  Image<uint8_t> image(20, 10, 8, 37);  // rows 37 bytes apart
  for (int y = 0; y < 10; ++y) {
    for (int x = 20; x < 37; ++x) image.at(x, y) = 255;  // padding: must be ignored
  }
  image.at(5, 4) = 100;
  image.at(6, 5) = 100;
  const std::vector<Centroid> found = Detect(image.View(), 10);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_FLOAT_EQ(found[0].x, 5.5f);
  EXPECT_FLOAT_EQ(found[0].y, 4.5f);
}

TEST(BlobDetector, SixteenBitImagesAndSaturation) {
  Image<uint16_t> image(70, 10, 12);  // 12 significant bits: saturation at 4095
  for (int x = 30; x < 36; ++x) image.at(x, 4) = 3000;
  image.at(33, 5) = 4095;
  image.at(60, 2) = 1000;
  const std::vector<Centroid> found = Detect(image.View(), 500);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].x, 60.0f);
  EXPECT_EQ(found[0].sum_intensity, 500);
  EXPECT_EQ(found[0].flags, 0u);
  EXPECT_TRUE(found[1].flags & kCentroidSaturated);
  EXPECT_EQ(found[1].peak, 4095);
  EXPECT_EQ(found[1].area, 7);
  // A threshold at the saturation level finds nothing.
  EXPECT_TRUE(Detect(image.View(), 4095).empty());
}

TEST(BlobDetector, FlagsBlobsTouchingEveryBorder) {
  Image<uint8_t> image(30, 30);
  image.at(0, 10) = 100;   // left
  image.at(29, 12) = 100;  // right
  image.at(10, 0) = 100;   // top
  image.at(12, 29) = 100;  // bottom
  image.at(15, 15) = 100;  // inside
  const std::vector<Centroid> found = Detect(image.View(), 10);
  ASSERT_EQ(found.size(), 5u);
  int clipped = 0;
  for (const Centroid& c : found) clipped += (c.flags & kCentroidClipped) != 0;
  EXPECT_EQ(clipped, 4);
}

TEST(BlobDetector, MaskedPixelsAreBackgroundAndBlobsBesideThemAreFlagged) {
  Image<uint8_t> image(40, 20);
  for (int y = 5; y < 8; ++y) {
    for (int x = 5; x < 12; ++x) image.at(x, y) = 100;
  }
  image.at(30, 10) = 100;
  PixelMask mask(40, 20);
  mask.AddRectangle({9, 0, 10, 20});  // columns 9 to 18
  mask.AddRectangle({29, 9, 3, 3});   // covers (30, 10)
  const std::vector<Centroid> found = Detect(image.View(), 10, Plain(), &mask);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].area, 12);  // columns 5 to 8 remain
  EXPECT_FLOAT_EQ(found[0].x, 6.5f);
  EXPECT_TRUE(found[0].flags & kCentroidClipped);
  // A blob diagonal to a masked pixel touches the mask too.
  Image<uint8_t> corner(20, 20);
  corner.at(10, 10) = 100;
  PixelMask diagonal(20, 20);
  diagonal.AddRectangle({11, 11, 1, 1});
  const std::vector<Centroid> touched = Detect(corner.View(), 10, Plain(), &diagonal);
  ASSERT_EQ(touched.size(), 1u);
  EXPECT_TRUE(touched[0].flags & kCentroidClipped);
}

TEST(BlobDetector, FiltersByAreaAndRoundness) {
  Image<uint8_t> image(60, 20);
  image.at(2, 2) = 100;                                // area 1
  for (int x = 10; x < 30; ++x) image.at(x, 5) = 100;  // a line, area 20
  for (int y = 10; y < 14; ++y) {
    for (int x = 40; x < 44; ++x) image.at(x, y) = 100;  // a square, area 16
  }
  DetectorOptions options = Plain();
  options.min_area = 2;
  options.max_area = 18;
  DetectStats stats;
  std::vector<Centroid> found = Detect(image.View(), 10, options, nullptr, &stats);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].area, 16);
  EXPECT_FLOAT_EQ(found[0].roundness, 1.0f);
  EXPECT_EQ(stats.components, 3);
  EXPECT_EQ(stats.too_small, 1);
  EXPECT_EQ(stats.too_large, 1);
  options.max_area = 100;
  options.min_roundness = 0.5;
  stats = {};
  found = Detect(image.View(), 10, options, nullptr, &stats);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(stats.not_round, 1);
  EXPECT_EQ(stats.centroids, 1);
}

TEST(BlobDetector, OptionsSayWhichFieldIsWrong) {
  DetectorOptions options;
  EXPECT_NO_THROW(options.Validate());
  auto message = [](const DetectorOptions& o) {
    return test::ExpectOptionsError([&] { o.Validate(); });
  };
  options.min_area = 0;
  EXPECT_NE(message(options).find("DetectorOptions.min_area"), std::string::npos);
  options = {};
  options.max_area = 1;
  EXPECT_NE(message(options).find("DetectorOptions.max_area"), std::string::npos);
  options = {};
  options.min_roundness = 1.5;
  EXPECT_NE(message(options).find("DetectorOptions.min_roundness"), std::string::npos);
}

// A plain reference: 8-connected flood fill over pixels > t.
struct Reference {
  int64_t area, s0, sx, sy;
};

template <typename Pixel>
std::vector<Reference> FloodFill(const Image<Pixel>& image, int t) {
  std::vector<int> label(static_cast<size_t>(image.width) * image.height, -1);
  std::vector<Reference> blobs;
  std::vector<std::pair<int, int>> stack;
  auto value = [&](int x, int y) { return static_cast<int>(image.pixels[y * image.stride + x]); };
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (value(x, y) <= t || label[y * image.width + x] >= 0) continue;
      Reference r{0, 0, 0, 0};
      stack.push_back({x, y});
      label[y * image.width + x] = static_cast<int>(blobs.size());
      while (!stack.empty()) {
        auto [px, py] = stack.back();
        stack.pop_back();
        const int w = value(px, py) - t;
        ++r.area;
        r.s0 += w;
        r.sx += int64_t{w} * px;
        r.sy += int64_t{w} * py;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int qx = px + dx, qy = py + dy;
            if (qx < 0 || qy < 0 || qx >= image.width || qy >= image.height) continue;
            if (value(qx, qy) <= t || label[qy * image.width + qx] >= 0) continue;
            label[qy * image.width + qx] = static_cast<int>(blobs.size());
            stack.push_back({qx, qy});
          }
        }
      }
      blobs.push_back(r);
    }
  }
  return blobs;
}

template <typename Pixel>
void CompareWithFloodFill(int width, int height, int max_value, double density, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int> bright(0, max_value);
  Image<Pixel> image(width, height, sizeof(Pixel) == 1 ? 8 : 16, width + 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (u(rng) < density) image.at(x, y) = static_cast<Pixel>(bright(rng));
    }
  }
  const int t = max_value / 3;
  std::vector<Reference> expected = FloodFill(image, t);
  std::vector<Centroid> found = Detect(image.View(), t);
  ASSERT_EQ(found.size(), expected.size()) << "seed " << seed;
  // Both are in raster order of each blob's first pixel.
  for (size_t i = 0; i < found.size(); ++i) {
    EXPECT_EQ(found[i].area, expected[i].area) << i;
    EXPECT_EQ(found[i].sum_intensity, static_cast<float>(expected[i].s0)) << i;
    EXPECT_NEAR(found[i].x, static_cast<double>(expected[i].sx) / expected[i].s0, 1e-3) << i;
    EXPECT_NEAR(found[i].y, static_cast<double>(expected[i].sy) / expected[i].s0, 1e-3) << i;
  }
}

TEST(BlobDetector, AgreesWithAFloodFillOnRandomImages) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    for (double density : {0.02, 0.3, 0.7}) {  // sparse dots to labyrinths
      CompareWithFloodFill<uint8_t>(131, 57, 255, density, seed);
      CompareWithFloodFill<uint16_t>(77, 41, 65535, density, seed + 100);
    }
  }
}

TEST(BlobDetector, ReusesItsWorkspaceAcrossImagesOfOtherSizes) {
  BlobDetector detector(Plain());
  std::vector<Centroid> out;
  DetectStats stats;
  Image<uint8_t> big(300, 200), small(20, 10);
  for (int x = 0; x < 300; x += 3) big.at(x, 100) = 200;
  small.at(4, 4) = 200;
  detector.Detect(big.View(), ThresholdLevel{10, 0, 0}, nullptr, &out, &stats);
  EXPECT_EQ(out.size(), 100u);
  out.clear();
  detector.Detect(small.View(), ThresholdLevel{10, 0, 0}, nullptr, &out, &stats);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].x, 4.0f);
  EXPECT_EQ(stats.centroids, 101);
  ASSERT_EQ(detector.runs().size(), 1u);
  EXPECT_EQ(detector.runs()[0].x0, 4);
  EXPECT_EQ(detector.runs()[0].x1, 5);
}

}  // namespace
}  // namespace mc
