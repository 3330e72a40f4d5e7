// The C3D reader on real files of many writers (../shared/data/c3d-conformance
// and ../shared/data/markers), and on truncated and damaged copies of them.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <random>
#include <set>

#include "formats/c3d/c3d.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

bool HasWarning(const C3dFile& f, const std::string& part) {
  return std::any_of(f.warnings.begin(), f.warnings.end(),
                     [&](const std::string& w) { return w.find(part) != std::string::npos; });
}

std::vector<uint8_t> Bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}

TEST(C3dConformance, SixEncodingsOfSample01GiveTheSameTrial) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance");
  const C3dFile reference = ReadC3dFile((shared_path / "c3dorg_sample01_Eb015pi.c3d").string());
  EXPECT_EQ(reference.processor, C3dProcessor::kIntel);
  EXPECT_FALSE(reference.float_storage);
  ASSERT_EQ(reference.num_points, 26);
  ASSERT_EQ(reference.num_frames, 450);
  EXPECT_EQ(reference.labels[0], "RFT1");
  EXPECT_DOUBLE_EQ(reference.frame_rate_hz, 50);
  const double scale = std::abs(reference.scale);
  EXPECT_NEAR(scale, 1.0 / 12, 1e-6);
  const std::pair<const char*, C3dProcessor> files[] = {
      {"c3dorg_sample01_Eb015pr.c3d", C3dProcessor::kIntel},
      {"c3dorg_sample01_Eb015si.c3d", C3dProcessor::kMips},
      {"c3dorg_sample01_Eb015sr.c3d", C3dProcessor::kMips},
      {"c3dorg_sample01_Eb015vi.c3d", C3dProcessor::kDec},
      {"c3dorg_sample01_Eb015vr.c3d", C3dProcessor::kDec},
      {"c3dorg_sample08_TESTAPI.c3d", C3dProcessor::kIntel},
      {"c3dorg_sample08_TESTBPI.c3d", C3dProcessor::kIntel},
      {"c3dorg_sample08_TESTCPI.c3d", C3dProcessor::kIntel},
      {"c3dorg_sample08_TESTDPI.c3d", C3dProcessor::kIntel}};
  for (const auto& [name, processor] : files) {
    SCOPED_TRACE(name);
    const C3dFile f = ReadC3dFile((shared_path / name).string());
    EXPECT_EQ(f.processor, processor);
    EXPECT_EQ(f.float_storage, std::string(name).find("r.c3d") != std::string::npos);
    EXPECT_EQ(f.labels, reference.labels);
    EXPECT_EQ(f.num_frames, reference.num_frames);
    EXPECT_DOUBLE_EQ(f.frame_rate_hz, reference.frame_rate_hz);
    EXPECT_EQ(f.units, "mm");
    ASSERT_EQ(f.position.size(), reference.position.size());
    // Same storage: bit-identical; int16 against float: within the scale.
    const double tolerance = f.float_storage ? scale / 2 + 1e-4 : 0.0;
    int compared = 0;
    for (size_t k = 0; k < f.position.size(); ++k) {
      ASSERT_EQ(std::isnan(f.position[k]), std::isnan(reference.position[k])) << "value " << k;
      if (std::isnan(f.position[k])) continue;
      ASSERT_LE(std::abs(f.position[k] - reference.position[k]), tolerance) << "value " << k;
      ++compared;
    }
    EXPECT_GT(compared, 30000);
  }
}

TEST(C3dConformance, EveryFileReadsWithItsKnownShape) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance");
  struct Expected {
    const char* name;
    int points, frames, first_frame;
    double rate;
    const char* units;
  };
  const Expected expected[] = {
      {"btk_Gait.c3d", 33, 487, 1, 100, "mm"},
      {"btk_MyCube.c3d", 14, 1, 1, 50, "mm"},
      {"btk_mocap36.c3d", 36, 1380, 1, 100, "mm"},
      {"c3dorg_sample13_Dance.c3d", 40, 499, 1, 65.0533, "mm"},
      {"c3dorg_sample13_golfswing.c3d", 29, 514, 1, 107.527, "mm"},
      {"c3dorg_sample20_phasespace_sample.c3d", 40, 701, 1, 30, "mm"},
      {"c3dorg_sample21_sample21.c3d", 14, 574, 1, 60, "mm"},
      {"c3dorg_sample24_MotionMonitorC3D.c3d", 8, 840, 1, 140, "m"},
      {"c3dorg_sample28_dynamic.C3D", 34, 296, 1, 100, "mm"},
      {"c3dorg_sample28_standing.C3D", 38, 200, 1, 100, "mm"},
      {"c3dorg_sample28_type1.C3D", 28, 296, 1, 100, "mm"},
      {"../markers/cmu_85_02.c3d", 41, 810, 1, 120, "mm"},
      {"../markers/PiG_Calibration-FlatFoot-Full.c3d", 137, 94, 30, 100, "mm"},
      {"../markers/PiG_Motion-FlatFoot-Full.c3d", 193, 315, 148, 100, "mm"},
  };
  for (const Expected& e : expected) {
    SCOPED_TRACE(e.name);
    const C3dFile f = ReadC3dFile((shared_path / e.name).string());
    EXPECT_EQ(f.num_points, e.points);
    EXPECT_EQ(f.num_frames, e.frames);
    EXPECT_EQ(f.first_frame, e.first_frame);
    EXPECT_NEAR(f.frame_rate_hz, e.rate, 1e-3);
    EXPECT_EQ(f.units, e.units);
    EXPECT_EQ(static_cast<int>(f.labels.size()), e.points);
    for (const std::string& label : f.labels) EXPECT_FALSE(label.empty());
    // Some value of the trial is a real coordinate, and every value is NaN or finite.
    int present = 0;
    for (double v : f.position) present += std::isfinite(v);
    EXPECT_GT(present, 0);
  }
}

TEST(C3dConformance, KnownWriterDefectsUseTheFallbacks) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance");
  // sample13: a wrong parameter block count and POINT:DATA_START 0.
  const C3dFile dance = ReadC3dFile((shared_path / "c3dorg_sample13_Dance.c3d").string());
  EXPECT_TRUE(HasWarning(dance, "DATA_START is missing or 0"));
  EXPECT_TRUE(HasWarning(dance, "its parameters run on"));
  // sample08 leaves room between the parameters and the data: no defect.
  const C3dFile moved = ReadC3dFile((shared_path / "c3dorg_sample08_TESTCPI.c3d").string());
  EXPECT_TRUE(moved.warnings.empty()) << moved.warnings.front();
  EXPECT_EQ(dance.data_start, dance.header_data_start);
  EXPECT_EQ(dance.labels[0], "Channel101");
  // sample20: no POINT:RATE and no labels.
  const C3dFile phasespace =
      ReadC3dFile((shared_path / "c3dorg_sample20_phasespace_sample.c3d").string());
  EXPECT_TRUE(HasWarning(phasespace, "POINT:RATE is missing"));
  EXPECT_DOUBLE_EQ(phasespace.frame_rate_hz, phasespace.header_rate);
  EXPECT_EQ(phasespace.labels[39], "POINT40");
  // sample28: no SCALE, DATA_START, RATE; type1 is the corrected file.
  const C3dFile dynamic = ReadC3dFile((shared_path / "c3dorg_sample28_dynamic.C3D").string());
  EXPECT_TRUE(HasWarning(dynamic, "POINT:SCALE is missing"));
  EXPECT_TRUE(HasWarning(dynamic, "POINT:RATE is missing"));
  EXPECT_TRUE(HasWarning(dynamic, "POINT:DATA_START is missing"));
  std::set<std::string> unique(dynamic.labels.begin(), dynamic.labels.end());
  EXPECT_LT(unique.size(), dynamic.labels.size()) << "sample28_dynamic has duplicate labels";
  const C3dFile type1 = ReadC3dFile((shared_path / "c3dorg_sample28_type1.C3D").string());
  EXPECT_TRUE(type1.warnings.empty()) << type1.warnings.front();
  // sample24 is in metres.
  const C3dFile metres =
      ReadC3dFile((shared_path / "c3dorg_sample24_MotionMonitorC3D.c3d").string());
  EXPECT_DOUBLE_EQ(metres.meters_per_unit, 1.0);
}

TEST(C3dConformance, PlugInGaitModelOutputsAreNotMarkers) {
  MC_REQUIRE_SHARED_DATA("markers/PiG_Motion-FlatFoot-Full.c3d");
  const std::vector<std::string> pig = {"LFHD", "RFHD", "LBHD", "RBHD", "C7",   "T10",  "CLAV",
                                        "STRN", "RBAK", "LSHO", "LELB", "LWRA", "LWRB", "LFIN",
                                        "RSHO", "RELB", "RWRA", "RWRB", "RFIN", "LASI", "RASI",
                                        "LPSI", "RPSI", "LTHI", "LKNE", "LTIB", "LANK", "LHEE",
                                        "LTOE", "RTHI", "RKNE", "RTIB", "RANK", "RHEE", "RTOE"};
  for (const char* name : {"PiG_Motion-FlatFoot-Full.c3d", "PiG_Calibration-FlatFoot-Full.c3d"}) {
    SCOPED_TRACE(name);
    const C3dFile f = ReadC3dFile((shared_path.parent_path() / name).string());
    std::set<std::string> markers;
    for (int i = 0; i < f.num_points; ++i) {
      if (f.kinds[i] == C3dPointKind::kMarker) markers.insert(f.labels[i]);
    }
    EXPECT_EQ(markers, std::set<std::string>(pig.begin(), pig.end()));
    auto kind_of = [&](const std::string& label) {
      const auto it = std::find(f.labels.begin(), f.labels.end(), label);
      EXPECT_NE(it, f.labels.end()) << label;
      return it == f.labels.end() ? C3dPointKind::kMarker : f.kinds[it - f.labels.begin()];
    };
    EXPECT_EQ(kind_of("LHipAngles"), C3dPointKind::kAngle);
    EXPECT_EQ(kind_of("HEDO"), C3dPointKind::kVirtual);
  }
  const C3dFile motion =
      ReadC3dFile((shared_path.parent_path() / "PiG_Motion-FlatFoot-Full.c3d").string());
  // The raw markers have gaps (negative residuals), but few.
  int missing = 0, total = 0;
  for (int i = 0; i < motion.num_points; ++i) {
    if (motion.kinds[i] != C3dPointKind::kMarker) continue;
    for (int t = 0; t < motion.num_frames; ++t, ++total) missing += std::isnan(motion.X(t, i, 0));
  }
  EXPECT_GT(missing, 0);
  EXPECT_LT(missing, total / 4);
}

TEST(C3dConformance, DecInt16GaitValuesAreStepsOfTheScale) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance/btk_Gait.c3d");
  const C3dFile f = ReadC3dFile(shared_path.string());
  EXPECT_EQ(f.processor, C3dProcessor::kDec);
  EXPECT_FALSE(f.float_storage);
  EXPECT_EQ(f.labels[0], "RSHO");
  // Scaled int16 values are multiples of the scale.
  for (int t = 0; t < f.num_frames; ++t) {
    const double x = f.X(t, 1, 0);
    if (std::isnan(x)) continue;
    EXPECT_NEAR(x / std::abs(f.scale), std::round(x / std::abs(f.scale)), 1e-6);
  }
}

TEST(C3dMalformed, EveryTruncationIsAnErrorNamingTheByteOrFrame) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance/btk_MyCube.c3d");
  const std::vector<uint8_t> whole = Bytes(shared_path);
  const C3dFile full = ParseC3d(whole, "cube.c3d");
  const int64_t data_end =
      (full.data_start - 1) * 512 +
      (full.num_points * 4 + full.header_analog_per_frame) * (full.float_storage ? 4 : 2);
  for (int64_t length = 0; length < static_cast<int64_t>(whole.size()); ++length) {
    const std::vector<uint8_t> cut(whole.begin(), whole.begin() + length);
    if (length >= data_end) {
      EXPECT_NO_THROW(ParseC3d(cut, "cube.c3d")) << length;
      continue;
    }
    const InputError e = test::ExpectInputError([&] { ParseC3d(cut, "cube.c3d"); });
    EXPECT_EQ(e.file(), "cube.c3d");
    EXPECT_TRUE(e.place().rfind("byte ", 0) == 0 || e.place().rfind("frame ", 0) == 0 ||
                e.place().rfind("parameter ", 0) == 0)
        << length << ": " << e.what();
  }
  const InputError e = test::ExpectInputError([&] {
    ParseC3d(std::vector<uint8_t>(whole.begin(), whole.begin() + data_end - 3), "cube.c3d");
  });
  EXPECT_EQ(e.place(), "frame 1");
  EXPECT_CONTAINS(e.what(), "truncated");
}

// A truncated copy of every conformance and marker file, cut inside a frame
// about a third of the way through: refused by default (the message points to
// allow_truncated), and with allow_truncated its complete frames, equal to the
// whole file's, and a warning counting the missing ones.
TEST(C3dMalformed, TruncatedCopiesGiveTheirCompleteFrames) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance");
  std::vector<std::filesystem::path> paths;
  for (const auto& dir : {shared_path, shared_path.parent_path() / "markers"}) {
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (ext == ".c3d") paths.push_back(entry.path());
    }
  }
  std::sort(paths.begin(), paths.end());
  ASSERT_GE(paths.size(), 20u);
  int cut_files = 0;
  for (const auto& path : paths) {
    SCOPED_TRACE(path.filename().string());
    const std::vector<uint8_t> whole = Bytes(path);
    const C3dFile full = ParseC3d(whole, "whole.c3d");
    if (full.num_frames < 3 || full.num_points == 0) continue;  // nothing to cut between
    const int64_t frame_bytes = (full.num_points * 4 + int64_t{full.header_analog_per_frame}) *
                                (full.float_storage ? 4 : 2);
    const int64_t data_begin = (full.data_start - 1) * int64_t{512};
    const int complete = full.num_frames / 3;
    const size_t length = data_begin + complete * frame_bytes + frame_bytes / 2;
    ASSERT_LT(length, whole.size());
    const std::vector<uint8_t> cut(whole.begin(), whole.begin() + length);
    const InputError e = test::ExpectInputError([&] { ParseC3d(cut, "cut.c3d"); });
    EXPECT_EQ(e.place(), "frame " + std::to_string(full.first_frame + complete));
    EXPECT_CONTAINS(e.what(), "--allow-truncated");
    C3dReadOptions options;
    options.allow_truncated = true;
    const C3dFile f = ParseC3d(cut, "cut.c3d", options);
    ASSERT_EQ(f.num_frames, complete);
    EXPECT_EQ(f.first_frame, full.first_frame);
    EXPECT_EQ(f.labels, full.labels);
    ASSERT_EQ(f.position.size(), static_cast<size_t>(complete) * full.num_points * 3);
    for (size_t k = 0; k < f.position.size(); ++k) {
      ASSERT_TRUE(f.position[k] == full.position[k] ||
                  (std::isnan(f.position[k]) && std::isnan(full.position[k])))
          << "value " << k;
    }
    EXPECT_TRUE(HasWarning(f, std::to_string(full.num_frames - complete) + " frames are missing"))
        << (f.warnings.empty() ? "" : f.warnings.back());
    ++cut_files;
  }
  EXPECT_GE(cut_files, 20);
  // Not one complete frame: refused even so.
  const std::vector<uint8_t> cube = Bytes(shared_path / "btk_MyCube.c3d");
  const C3dFile full = ParseC3d(cube, "cube.c3d");
  C3dReadOptions options;
  options.allow_truncated = true;
  const size_t data_begin = (full.data_start - 1) * 512;
  const InputError e = test::ExpectInputError([&] {
    ParseC3d(std::vector<uint8_t>(cube.begin(), cube.begin() + data_begin + 10), "cube.c3d",
             options);
  });
  EXPECT_EQ(e.place(), "frame 1");
}

TEST(C3dMalformed, DamagedBytesNeverCrash) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance/c3dorg_sample01_Eb015vi.c3d");
  const std::vector<uint8_t> whole = Bytes(shared_path);
  std::mt19937 rng(7);
  int errors = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<uint8_t> damaged = whole;
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int k = 0; k < edits; ++k) {
      // Mostly the header and the parameter section, where the structure is.
      const size_t at = rng() % 3 == 0 ? rng() % damaged.size() : rng() % 5120;
      damaged[at] = static_cast<uint8_t>(rng());
    }
    try {
      const C3dFile f = ParseC3d(damaged, "damaged.c3d");
      EXPECT_EQ(f.position.size(), static_cast<size_t>(f.num_frames) * f.num_points * 3);
      EXPECT_EQ(f.labels.size(), static_cast<size_t>(f.num_points));
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "damaged.c3d");
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
}

TEST(C3dMalformed, NotAC3dFile) {
  std::vector<uint8_t> text(1024, 'a');
  const InputError e = test::ExpectInputError([&] { ParseC3d(text, "x.c3d"); });
  EXPECT_EQ(e.place(), "byte 2");
  EXPECT_CONTAINS(e.what(), "not a C3D file");
  const InputError missing = test::ExpectInputError([&] { ReadC3dFile("/nonexistent/dir/x.c3d"); });
  EXPECT_CONTAINS(missing.what(), "cannot open");
}

}  // namespace
}  // namespace mc
