// Masks (rectangles, images, dilation, learning, the mc.masks file) and the
// automatic threshold's background estimate.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <tuple>

#include "core/util/error.h"
#include "tests/support/test_support.h"
#include "tools/mc-centroid/mask.h"
#include "tools/mc-centroid/threshold.h"

namespace mc {
namespace {

std::vector<uint8_t> Bitmap(const PixelMask& mask) {
  std::vector<uint8_t> bits;
  for (int y = 0; y < mask.height(); ++y) {
    for (int x = 0; x < mask.width(); ++x) bits.push_back(mask.masked(x, y));
  }
  return bits;
}

TEST(PixelMask, RectanglesAreClippedAndSpansListTheRest) {
  PixelMask mask(10, 4);
  EXPECT_TRUE(mask.empty());
  mask.AddRectangle({-3, 1, 5, 2});   // columns 0-1, rows 1-2
  mask.AddRectangle({8, 2, 10, 10});  // columns 8-9, rows 2-3
  EXPECT_EQ(mask.masked_pixels(), 4 + 4);
  ASSERT_EQ(mask.OpenSpans(0).size(), 1u);
  EXPECT_EQ(mask.OpenSpans(0)[0].x0, 0);
  EXPECT_EQ(mask.OpenSpans(0)[0].x1, 10);
  ASSERT_EQ(mask.OpenSpans(2).size(), 1u);
  EXPECT_EQ(mask.OpenSpans(2)[0].x0, 2);
  EXPECT_EQ(mask.OpenSpans(2)[0].x1, 8);
  EXPECT_TRUE(mask.masked(1, 1));
  EXPECT_FALSE(mask.masked(2, 1));
}

TEST(PixelMask, RectanglesCoverExactlyTheMaskedPixels) {
  std::mt19937 rng(3);
  PixelMask mask(40, 30);
  for (int i = 0; i < 12; ++i) {
    mask.AddRectangle({static_cast<int>(rng() % 40), static_cast<int>(rng() % 30),
                       1 + static_cast<int>(rng() % 9), 1 + static_cast<int>(rng() % 7)});
  }
  PixelMask rebuilt(40, 30);
  for (const MaskRect& r : mask.ToRectangles()) rebuilt.AddRectangle(r);
  EXPECT_EQ(Bitmap(rebuilt), Bitmap(mask));
  PixelMask one(8, 8);
  one.AddRectangle({2, 3, 4, 2});
  ASSERT_EQ(one.ToRectangles().size(), 1u);
  EXPECT_EQ(one.ToRectangles()[0], (MaskRect{2, 3, 4, 2}));
}

TEST(PixelMask, DilateGrowsBySquareMargins) {
  PixelMask mask(11, 11);
  mask.AddRectangle({5, 5, 1, 1});
  mask.Dilate(2);
  EXPECT_EQ(mask.masked_pixels(), 25);
  EXPECT_TRUE(mask.masked(3, 3));
  EXPECT_TRUE(mask.masked(7, 7));
  EXPECT_FALSE(mask.masked(2, 5));
  PixelMask edge(6, 6);
  edge.AddRectangle({0, 0, 1, 1});
  edge.Dilate(1);
  EXPECT_EQ(edge.masked_pixels(), 4);
}

TEST(MaskLearner, MasksWhatIsBrightOftenEnoughAndGrowsIt) {
  MaskLearner learner(20, 10);
  for (int i = 0; i < 10; ++i) {
    learner.AddForeground(4, 5, 7);                // a static reflection, every image
    if (i == 0) learner.AddForeground(8, 15, 16);  // once
    learner.EndImage();
  }
  const PixelMask any = learner.Learn(1, 0);
  EXPECT_EQ(any.masked_pixels(), 3);
  const PixelMask often = learner.Learn(5, 1);
  EXPECT_EQ(often.masked_pixels(), 4 * 3);  // columns 4-7, rows 3-5
  EXPECT_FALSE(often.masked(15, 8));
}

TEST(MaskFile, ReadsRectanglesAndImagesAndWritesThemBack) {
  test::TempDir dir;
  cv::Mat image = cv::Mat::zeros(12, 16, CV_8UC1);
  image.at<uint8_t>(3, 4) = 255;  // row 3, column 4
  ASSERT_TRUE(cv::imwrite(dir.File("cam02.png"), image));
  test::WriteTextFile(dir.File("masks.yaml"),
                      "format: mc.masks\n"
                      "format_version: 1\n"
                      "cameras:\n"
                      "  - id: cam01\n"
                      "    image_size: [16, 12]\n"
                      "    rectangles:\n"
                      "      - [0, 0, 2, 3]\n"
                      "  - id: cam02\n"
                      "    images: [cam02.png]\n");
  const MaskFile file = ReadMaskFile(dir.File("masks.yaml"));
  ASSERT_EQ(file.cameras.size(), 2u);
  const PixelMask a = BuildMask(file, file.cameras[0], 16, 12);
  const PixelMask b = BuildMask(file, file.cameras[1], 16, 12);
  EXPECT_EQ(a.masked_pixels(), 6);
  EXPECT_EQ(b.masked_pixels(), 1);
  EXPECT_TRUE(b.masked(4, 3));
  // The image size in the file must be the camera's.
  EXPECT_THROW(BuildMask(file, file.cameras[0], 20, 12), InputError);
  EXPECT_THROW(BuildMask(file, file.cameras[1], 20, 12), InputError);

  WriteMaskFile(dir.File("out.yaml"), {"cam01", "cam02"}, {a, b});
  const MaskFile again = ReadMaskFile(dir.File("out.yaml"));
  ASSERT_EQ(again.cameras.size(), 2u);
  EXPECT_EQ(again.cameras[1].id, "cam02");
  EXPECT_EQ(Bitmap(BuildMask(again, again.cameras[0], 16, 12)), Bitmap(a));
  EXPECT_EQ(Bitmap(BuildMask(again, again.cameras[1], 16, 12)), Bitmap(b));
}

TEST(MaskFile, ErrorsNameTheLineAndTheRule) {
  test::TempDir dir;
  struct Case {
    std::string text, fragment;
  } cases[] = {
      {"format: mc.masks\nformat_version: 1\ncameras:\n  - id: cam01\n    rectangle: []\n",
       "line 5: unknown key 'rectangle'"},
      {"format: mc.masks\nformat_version: 1\ncameras:\n  - id: cam01\n    rectangles:\n"
       "      - [1, 2, 3]\n",
       "line 6: a rectangle must be [x, y, width, height]"},
      {"format: mc.masks\nformat_version: 1\ncameras:\n  - id: cam01\n    rectangles:\n"
       "      - [1, 2, 0, 4]\n",
       "must be positive"},
      {"format: mc.masks\nformat_version: 1\ncameras:\n  - id: a\n  - id: a\n", "listed twice"},
      {"format: mc.masks\nformat_version: 2\ncameras: []\n", "format_version '2'"},
      {"format: mc.calibration\nformat_version: 1\ncameras: []\n", "not 'mc.masks'"},
      {"format: mc.masks\nformat_version: 1\ncameras:\n  - id: a\n    rectangles:\n"
       "      - [x, 2, 3, 4]\n",
       "x must be an integer"},
      {"cameras: [", "is not valid YAML"},
  };
  for (const Case& c : cases) {
    test::WriteTextFile(dir.File("m.yaml"), c.text);
    try {
      ReadMaskFile(dir.File("m.yaml"));
      ADD_FAILURE() << "no error for: " << c.text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.fragment), std::string::npos)
          << e.what() << "\nexpected: " << c.fragment;
    }
  }
  EXPECT_THROW(ReadMaskFile(dir.File("absent.yaml")), InputError);
  test::WriteTextFile(dir.File("m.yaml"),
                      "format: mc.masks\nformat_version: 1\ncameras:\n  - id: a\n"
                      "    images: [nothing.png]\n");
  const MaskFile file = ReadMaskFile(dir.File("m.yaml"));
  EXPECT_THROW(BuildMask(file, file.cameras[0], 8, 8), InputError);
}

TEST(BackgroundEstimator, FindsLevelAndNoiseOfNormalNoise) {
  for (const auto& [level, sd] :
       {std::pair{20.0, 3.0}, std::pair{0.0, 2.0}, std::pair{64.0, 1.5}}) {
    std::mt19937_64 rng(9);
    std::normal_distribution<double> noise(level, sd);
    std::vector<uint8_t> image(512 * 512);
    for (uint8_t& v : image)
      v = static_cast<uint8_t>(std::clamp(std::round(noise(rng)), 0.0, 255.0));
    // A few bright blobs (1.5 % of the pixels) must not move the estimate much.
    for (int k = 0; k < 4000; ++k) image[(k * 997) % image.size()] = 250;
    BackgroundEstimator estimator(8);
    estimator.Add({image.data(), 512, 512, 1, 8, 0});
    double background, noise_sd;
    estimator.Estimate(&background, &noise_sd);
    EXPECT_NEAR(background, level, 0.1 * sd + 0.1) << level;
    EXPECT_NEAR(noise_sd, sd, 0.1 * sd) << level;
  }
}

TEST(BackgroundEstimator, ManyBrightPixelsDoNotInflateTheNoise) {
  // 15 % of the pixels are blob pixels of any brightness (halos included).
  // A sensor with a black level keeps its lower half: within 15 %. One
  // whose noise is clipped at 0 has only two DN boundaries near the zero
  // that the dim halos crowd: within 35 % (the 84th and 97.7th percentiles
  // alone are ~150 DN apart here).
  for (const auto& [level, sd, tolerance] :
       {std::tuple{0.0, 2.0, 0.35}, std::tuple{16.0, 2.5, 0.15}}) {
    std::mt19937_64 rng(13);
    std::normal_distribution<double> noise(level, sd);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<uint8_t> image(512 * 512);
    for (uint8_t& v : image) {
      const double signal = u(rng) < 0.15 ? 220 * std::pow(u(rng), 2) : 0;
      v = static_cast<uint8_t>(std::clamp(std::round(noise(rng) + signal), 0.0, 255.0));
    }
    BackgroundEstimator estimator(8);
    estimator.Add({image.data(), 512, 512, 1, 8, 0});
    double background, noise_sd;
    estimator.Estimate(&background, &noise_sd);
    EXPECT_NEAR(noise_sd, sd, tolerance * sd) << level;
    EXPECT_NEAR(background, level, 0.5 * sd) << level;
  }
}

TEST(BackgroundEstimator, ADarkSensorHasNoNoiseAndSixteenBitsWork) {
  std::vector<uint8_t> dark(64 * 64, 0);
  BackgroundEstimator estimator(8);
  estimator.Add({dark.data(), 64, 64, 1, 8, 0});
  double background = -1, noise_sd = -1;
  estimator.Estimate(&background, &noise_sd);
  EXPECT_EQ(noise_sd, 0.0);
  EXPECT_NEAR(background, 0.0, 0.5);

  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(4000, 300);
  std::vector<uint16_t> wide(256 * 256);
  for (uint16_t& v : wide) v = static_cast<uint16_t>(std::round(noise(rng)));
  BackgroundEstimator wide_estimator(16);
  wide_estimator.Add({wide.data(), 256, 256, 2, 16, 0});
  wide_estimator.Estimate(&background, &noise_sd);
  EXPECT_NEAR(background, 4000, 30);
  EXPECT_NEAR(noise_sd, 300, 30);

  BackgroundEstimator empty(8);
  empty.Estimate(&background, &noise_sd);
  EXPECT_EQ(background, 0.0);
  EXPECT_EQ(noise_sd, 0.0);
}

TEST(AutoThreshold, IsTheLargerOfTheNoiseAndContrastMarginsBelowSaturation) {
  EXPECT_EQ(AutoThreshold(0.0, 2.0, 6.0, 10.0, 255), 12);
  EXPECT_EQ(AutoThreshold(0.2, 0.1, 6.0, 10.0, 255), 10);
  EXPECT_EQ(AutoThreshold(16.0, 3.0, 6.0, 10.0, 255), 34);
  EXPECT_EQ(AutoThreshold(250.0, 3.0, 6.0, 10.0, 255), 254);
}

}  // namespace
}  // namespace mc
