// The TRC reader on OpenSim's and BTK's edge-case files (../shared/data/
// trc-conformance), on damaged text, and the writer's round trip.

#include "formats/trc/trc.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "formats/c3d/c3d.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

int CountMissing(const TrcFile& f) {
  int n = 0;
  for (int t = 0; t < f.num_frames(); ++t) {
    for (int k = 0; k < f.num_markers(); ++k) n += std::isnan(f.X(t, k, 0));
  }
  return n;
}

bool HasWarning(const TrcFile& f, const std::string& part) {
  return std::any_of(f.warnings.begin(), f.warnings.end(),
                     [&](const std::string& w) { return w.find(part) != std::string::npos; });
}

TEST(TrcConformance, EveryFileReadsWithItsKnownShape) {
  MC_REQUIRE_SHARED_DATA("trc-conformance");
  struct Expected {
    const char* name;
    int markers, frames;
    double rate;
    const char* units;
    int missing;
    const char* first_name;
  };
  const Expected expected[] = {
      {"std_walking5_markers.trc", 40, 112, 250, "mm", 2077, "LTH3"},
      {"std_walking2_markers.trc", 44, 126, 250, "mm", 2809, "RTH1"},
      {"dataWithNaNsOfDifferentCases.trc", 14, 5, 250, "mm", 5, "toe"},
      {"dataWithBlanksForMissingMarkers.trc", 40, 464, 250, "mm", 15005, "LTH3"},
      {"dataWithEformat.trc", 14, 5, 119.88012, "m", 0, "RFAsuperior"},
      {"btk_Gait.trc", 33, 487, 100, "mm", 7306, "R.Shoulder"},
      {"dataWithNaNsWithSpaces.trc", 42, 427, 100, "mm", 22, "LASI"},
      {"exampleFormat.trc", 3, 5, 100, "m", 2, "marker1"},
  };
  for (const Expected& e : expected) {
    SCOPED_TRACE(e.name);
    const TrcFile f = ReadTrcFile((shared_path / e.name).string());
    EXPECT_EQ(f.num_markers(), e.markers);
    EXPECT_EQ(f.num_frames(), e.frames);
    EXPECT_DOUBLE_EQ(f.data_rate_hz, e.rate);
    EXPECT_EQ(f.units, e.units);
    EXPECT_EQ(CountMissing(f), e.missing);
    EXPECT_EQ(f.marker_names[0], e.first_name);
    EXPECT_EQ(f.frame_numbers[0], 1);
    EXPECT_EQ(f.unnamed_offsets.size(), f.frame_numbers.size() + 1);
  }
}

TEST(TrcConformance, ExampleFormatValuesBlanksAndNaNs) {
  MC_REQUIRE_SHARED_DATA("trc-conformance/exampleFormat.trc");
  const TrcFile f = ReadTrcFile(shared_path.string());
  EXPECT_DOUBLE_EQ(f.meters_per_unit, 1.0);
  EXPECT_TRUE(std::isnan(f.X(0, 0, 0)));  // blanks
  EXPECT_DOUBLE_EQ(f.X(0, 1, 0), -0.152);
  EXPECT_TRUE(std::isnan(f.X(2, 1, 2)));  // Nan nan NAN
  EXPECT_DOUBLE_EQ(f.X(4, 2, 2), -1.7);
  EXPECT_DOUBLE_EQ(f.times_s[0], 0.01);
  const TrcFile e = ReadTrcFile((shared_path.parent_path() / "dataWithEformat.trc").string());
  EXPECT_DOUBLE_EQ(e.X(0, 0, 0), -0.273);
  EXPECT_DOUBLE_EQ(e.X(0, 0, 2), -1.57);
}

TEST(TrcConformance, BtkGaitHasUnnamedPointsAndAgreesWithItsC3d) {
  MC_REQUIRE_SHARED_DATA("trc-conformance/btk_Gait.trc");
  const TrcFile trc = ReadTrcFile(shared_path.string());
  EXPECT_TRUE(HasWarning(trc, "NumMarkers is 66"));
  EXPECT_TRUE(HasWarning(trc, "unnamed points"));
  EXPECT_GT(trc.unnamed_offsets.back(), 0);
  const std::filesystem::path c3d_path =
      shared_path.parent_path().parent_path() / "c3d-conformance" / "btk_Gait.c3d";
  if (!std::filesystem::exists(c3d_path)) {
    if (test::SharedDataRequired()) FAIL() << c3d_path << " is absent (MC_SHARED_DATA_REQUIRED)";
    GTEST_SKIP() << c3d_path << " is absent";
  }
  const C3dFile c3d = ReadC3dFile(c3d_path.string());
  ASSERT_EQ(c3d.num_frames, trc.num_frames());
  ASSERT_EQ(c3d.num_points, trc.num_markers());
  // The same trial, frame for frame: where both have a marker, the mean
  // distance is small against a frame's motion (the TRC was resampled from
  // other data, so the values are not the C3D's int16 steps).
  auto mean_difference = [&](int shift) {
    double sum = 0;
    int n = 0;
    for (int t = 0; t + shift < trc.num_frames(); ++t) {
      for (int k = 0; k < trc.num_markers(); ++k) {
        if (t + shift < 0 || std::isnan(trc.X(t, k, 0)) || std::isnan(c3d.X(t + shift, k, 0)))
          continue;
        for (int a = 0; a < 3; ++a) sum += std::abs(trc.X(t, k, a) - c3d.X(t + shift, k, a));
        ++n;
      }
    }
    return std::make_pair(sum / std::max(3 * n, 1), n);
  };
  const auto [same, compared] = mean_difference(0);
  EXPECT_LT(same, mean_difference(1).first);
  EXPECT_LT(same, mean_difference(-1).first);
  EXPECT_GT(compared, 5000);
  EXPECT_LT(same, 1.5) << "mm per coordinate";
}

const char* kSmall =
    "PathFileType\t4\t(X/Y/Z)\tsmall.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
    "OrigNumFrames\n"
    "100\t100\t4\t2\tmm\t100\t1\t3\n"
    "Frame#\tTime\tA\t\t\tB\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
    "\n"
    "7\t0.00\t1\t2\t3\t4\t5\t6\n"
    "8\t0.01\t0\t0\t0\t 4.5 \t5\t6e1\n"
    "9\t0.02\t1\t2\t3\n";

TEST(TrcRead, ZerosAndShortRowsAreMissingAndTheHeaderCountIsAWarning) {
  const TrcFile f = ParseTrc(kSmall, "small.trc");
  ASSERT_EQ(f.num_frames(), 3);
  EXPECT_EQ(f.frame_numbers, (std::vector<int64_t>{7, 8, 9}));
  EXPECT_TRUE(std::isnan(f.X(1, 0, 0)));  // 0,0,0
  EXPECT_DOUBLE_EQ(f.X(1, 1, 0), 4.5);
  EXPECT_DOUBLE_EQ(f.X(1, 1, 2), 60);
  EXPECT_TRUE(std::isnan(f.X(2, 1, 0)));  // the row ends early
  EXPECT_TRUE(HasWarning(f, "NumFrames is 4 but the file has 3 rows"));
  TrcReadOptions keep_zeros;
  keep_zeros.zero_is_missing = false;
  EXPECT_DOUBLE_EQ(ParseTrc(kSmall, "small.trc", keep_zeros).X(1, 0, 0), 0.0);
}

TEST(TrcRead, PathFileTypeMayBeFollowedBySpaces) {
  // An OpenCap-era writer: "PathFileType  4\t(X/Y/Z)\tpath", CRLF line ends.
  std::string text = kSmall;
  text.replace(0, text.find('\n'), "PathFileType  4\t(X/Y/Z) C:\\data\\small.trc\r");
  const TrcFile f = ParseTrc(text, "spaces.trc");
  ASSERT_EQ(f.num_frames(), 3);
  EXPECT_DOUBLE_EQ(f.X(1, 1, 0), 4.5);
  EXPECT_THROW(ParseTrc("PathFileTypes\t4\n" + text.substr(text.find('\n') + 1), "x.trc"),
               InputError);
}

TEST(TrcRead, ErrorsNameTheLineAndColumn) {
  const std::string text = kSmall;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  test::ExpectInputError([&] { ParseTrc(with("0.01\t0\t0", "0.01\t0\tx0"), "s.trc"); }, "s.trc", 8,
                         {"column 4", "'x0' is not a number"});
  test::ExpectInputError([&] { ParseTrc(with("8\t0.01", "6\t0.01"), "s.trc"); }, "s.trc", 8,
                         {"does not follow frame 7"});
  test::ExpectInputError([&] { ParseTrc(with("\tmm\t", "\tfurlong\t"), "s.trc"); }, "s.trc", 3,
                         {"unknown Units"});
  test::ExpectInputError(
      [&] { ParseTrc(with("9\t0.02\t1\t2\t3", "9\t0.02\t1\t2\t3\t4\t5\t6\t7"), "s.trc"); }, "s.trc",
      9, {"multiple of 3"});
  test::ExpectInputError([&] { ParseTrc("hello\n", "s.trc"); }, "s.trc", 1, {"not a TRC file"});
  test::ExpectInputError([&] { ParseTrc("", "s.trc"); }, "s.trc", 1, {"the file is empty"});
  test::ExpectInputError([&] { ParseTrc("\r\n\n", "s.trc"); }, "s.trc", 1, {"the file is empty"});
  test::ExpectInputError([&] { ParseTrc("PathFileType\t4\t(X/Y/Z)\ts.trc\nDataRate\n", "s.trc"); },
                         "s.trc", 2, {"header ends after 2 line(s)", "cut short"});
  test::ExpectInputError([&] { ParseTrc(with("100\t100\t4", "0\t100\t4"), "s.trc"); }, "s.trc", 3,
                         {"DataRate"});
}

TEST(TrcRead, DamagedTextIsReadOrRefusedNeverACrash) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 2000; ++trial) {
    const std::string damaged = test::DamageText(kSmall, "\t\n 0123456789.-eNaX", 4, rng);
    try {
      const TrcFile f = ParseTrc(damaged, "d.trc");
      EXPECT_EQ(f.position.size(), static_cast<size_t>(f.num_frames()) * f.num_markers() * 3);
      EXPECT_EQ(f.unnamed_offsets.size(), f.frame_numbers.size() + 1);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "d.trc");
    }
  }
}

TEST(TrcWrite, RoundTripReproducesEveryDouble) {
  TrcWriteData data;
  data.marker_names = {"LASI", "RASI", "C7"};
  data.num_frames = 50;
  data.frame_rate_hz = 120;
  data.first_frame = 17;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < data.num_frames * 3 * 3; ++i) data.position_m.push_back(u(rng));
  for (int a = 0; a < 3; ++a) data.position_m[(5 * 3 + 1) * 3 + a] = std::nan("");
  test::TempDir dir;
  const std::string path = dir.File("x.trc");
  WriteTrcFile(path, data);
  const TrcFile f = ReadTrcFile(path);
  EXPECT_TRUE(f.warnings.empty());
  EXPECT_EQ(f.marker_names, data.marker_names);
  ASSERT_EQ(f.num_frames(), data.num_frames);
  EXPECT_EQ(f.frame_numbers[0], 17);
  EXPECT_DOUBLE_EQ(f.data_rate_hz, 120);
  EXPECT_EQ(f.units, "mm");
  for (size_t k = 0; k < data.position_m.size(); ++k) {
    if (std::isnan(data.position_m[k])) {
      EXPECT_TRUE(std::isnan(f.position[k]));
      continue;
    }
    // mm written in shortest exact form: the mm value comes back bit for bit.
    ASSERT_EQ(f.position[k], data.position_m[k] * 1000.0) << k;
    ASSERT_EQ(static_cast<float>(f.position[k] * f.meters_per_unit),
              static_cast<float>(data.position_m[k]));
  }
}

}  // namespace
}  // namespace mc

namespace mc {
namespace {

// MC_REQUIRE_SHARED_DATA: skipped without the data, failed when CI requires
// it (.ci/run sets MC_SHARED_DATA_REQUIRED=1). This binary runs one of its
// own shared-data tests with the data pointed away.
TEST(SharedDataGuard, FailsInsteadOfSkippingWhenTheDataIsRequired) {
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string run =
      "MC_SHARED_DATA=/nonexistent/shared-data " + self +
      " --gtest_filter=TrcConformance.BtkGaitHasUnnamedPointsAndAgreesWithItsC3d";
  const test::CommandResult skipped = test::RunCommand("MC_SHARED_DATA_REQUIRED=0 " + run);
  EXPECT_EQ(skipped.exit_code, 0) << skipped.out;
  EXPECT_NE(skipped.out.find("is absent: this test needs the shared real data"), std::string::npos)
      << skipped.out;
  const test::CommandResult failed = test::RunCommand("MC_SHARED_DATA_REQUIRED=1 " + run);
  EXPECT_NE(failed.exit_code, 0) << failed.out;
  EXPECT_NE(failed.out.find("MC_SHARED_DATA_REQUIRED is set"), std::string::npos) << failed.out;
}

}  // namespace
}  // namespace mc
