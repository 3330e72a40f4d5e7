// mc-export end to end in-process (RunExport) and through the executable:
// stage files of the virtual studio (mc-synth) as BVH, TRC and CSV; the
// errors for input kinds that do not fit, bad ranges and bad options.

#include "tools/mc-export/export.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/util/error.h"
#include "formats/c3d/c3d.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/frames_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/subject/bvh.h"
#include "formats/trc/trc.h"
#include "tests/support/expect_error.h"
#include "tests/tools/mc-export/export_test_util.h"
#include "tools/mc-export/bvh_writer.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::vector<std::string>> Split(const std::string& text, char separator) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    std::vector<std::string> fields;
    size_t start = 0;
    while (true) {
      const size_t end = line.find(separator, start);
      fields.push_back(line.substr(start, end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    rows.push_back(fields);
  }
  return rows;
}

double Number(const std::string& field) {
  return field.empty() ? std::nan("") : std::strtod(field.c_str(), nullptr);
}

class ExportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    SynthOptions synth;
    synth.model = "human41";
    synth.duration_s = 0.5;
    synth.pose_path = File("trial.pose.h5");
    synth.labels_path = File("trial.labels.h5");
    synth.points_path = File("trial.m3d.h5");
    synth.centroids_path = File("trial.c2d.h5");
    synth.frames_path = File("trial.frames.h5");
    RunSynth(synth);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string File(const std::string& name) { return dir_->File(name); }

  static ExportSummary Export(const std::string& input, const std::string& output,
                              const std::string& frames = "", const std::string& units = "",
                              const std::string& up = "z") {
    ExportOptions options;
    options.input_path = File(input);
    options.output_path = File(output);
    options.frames = frames;
    options.units = units;
    options.up = up;
    return RunExport(options);
  }

  static test::TempDir* dir_;
};

test::TempDir* ExportTest::dir_ = nullptr;

// The BVH of a pose file, read back with the project's BVH importer,
// reproduces the pose file's link origins (the default unit is cm).
TEST_F(ExportTest, BvhOfAPoseFileReproducesItsLinkOrigins) {
  const PoseData pose = ReadPoseFile(File("trial.pose.h5"));
  const Model model = ParseModelYaml(pose.trial.model_yaml, "model");
  const Eigen::MatrixXd q =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          pose.q.data(), pose.num_frames, pose.num_coordinates());
  for (const char* up : {"z", "y"}) {
    const ExportSummary summary = Export("trial.pose.h5", "trial.bvh", "4:11", "", up);
    EXPECT_EQ(summary.format, ExportFormat::kBvh);
    EXPECT_EQ(summary.frames_written, 7);
    EXPECT_EQ(summary.first_frame, 4);
    EXPECT_EQ(summary.frames_in_file, pose.num_frames);
    EXPECT_EQ(summary.columns, 6 + 3 * (model.num_links() - 1));
    EXPECT_EQ(summary.frames_held, 0);
    const BvhFile bvh = ReadBvhFile(File("trial.bvh"));
    ASSERT_EQ(bvh.num_frames, 7);
    EXPECT_NEAR(bvh.frame_time_s, 1.0 / pose.trial.frame_rate_hz, 1e-9);
    BvhImportOptions import;
    import.world_up = up;
    const Model back = ModelFromBvh(bvh, import);
    const Eigen::MatrixXd q_back = PoseFromBvhMotion(bvh, back, 0.01);
    const auto expected = test::LinkOrigins(model, q.middleRows(4, 7));
    const auto actual = test::LinkOrigins(back, q_back);
    double worst = 0;
    for (int l = 0; l < model.num_links(); ++l) {
      const int b = back.FindLink(model.link(l).name);
      ASSERT_GE(b, 0);
      for (int t = 0; t < 7; ++t) worst = std::max(worst, (expected[t][l] - actual[t][b]).norm());
    }
    EXPECT_LT(worst, 1e-6) << "up " << up;
  }
}

TEST_F(ExportTest, FailedPosesHoldTheLastUsableOne) {
  PoseData pose = ReadPoseFile(File("trial.pose.h5"));
  const int dof = pose.num_coordinates();
  for (int t : {0, 5, 6}) {
    for (int i = 0; i < dof; ++i) pose.q[t * dof + i] = std::nan("");
    pose.status[t] = kPoseFailed;
  }
  Provenance provenance;
  provenance.creator = "export_test";
  WritePoseFile(File("failed.pose.h5"), pose, provenance);
  const ExportSummary summary = Export("failed.pose.h5", "failed.bvh");
  EXPECT_EQ(summary.frames_held, 3);
  const BvhFile bvh = ReadBvhFile(File("failed.bvh"));
  EXPECT_EQ(bvh.motion.row(0), bvh.motion.row(1));  // the first usable one
  EXPECT_EQ(bvh.motion.row(5), bvh.motion.row(4));
  EXPECT_EQ(bvh.motion.row(6), bvh.motion.row(4));
  EXPECT_NE(bvh.motion.row(7), bvh.motion.row(4));
}

// Dropped frames (gaps in frame_index) are counted; CSV and TRC keep the
// recording's frame numbers and times.
TEST_F(ExportTest, GapsInTheFrameNumbersAreCounted) {
  PoseData pose = ReadPoseFile(File("trial.pose.h5"));
  for (size_t t = 7; t < pose.trial.frame_index.size(); ++t) pose.trial.frame_index[t] += 5;
  Provenance provenance;
  provenance.creator = "export_test";
  WritePoseFile(File("gaps.pose.h5"), pose, provenance);
  EXPECT_EQ(Export("gaps.pose.h5", "gaps.bvh").frame_gaps, 1);
  EXPECT_EQ(Export("gaps.pose.h5", "gaps.bvh", "8:").frame_gaps, 0);
  EXPECT_EQ(Export("gaps.pose.h5", "gaps.csv").frame_gaps, 1);
  const auto rows = Split(ReadText(File("gaps.csv")), ',');
  EXPECT_EQ(rows[1 + 6][0], std::to_string(pose.trial.frame_index[6]));
  EXPECT_EQ(rows[1 + 7][0], std::to_string(pose.trial.frame_index[6] + 6));
  EXPECT_EQ(Number(rows[1 + 7][1]), pose.trial.frame_index[7] / pose.trial.frame_rate_hz);
}

TEST_F(ExportTest, TrcOfALabelsFile) {
  const LabelsData labels = ReadLabelsFile(File("trial.labels.h5"));
  const ExportSummary summary = Export("trial.labels.h5", "trial.trc", "2:");
  EXPECT_EQ(summary.format, ExportFormat::kTrc);
  EXPECT_EQ(summary.columns, labels.num_markers());
  const int64_t frames = labels.num_frames - 2;
  EXPECT_EQ(summary.frames_written, frames);
  const auto rows = Split(ReadText(File("trial.trc")), '\t');
  ASSERT_EQ(static_cast<int64_t>(rows.size()), 6 + frames);
  EXPECT_EQ(rows[0][0], "PathFileType");
  EXPECT_EQ(rows[0][3], "trial.trc");
  EXPECT_EQ(rows[1][4], "Units");
  EXPECT_EQ(Number(rows[2][0]), labels.trial.frame_rate_hz);
  EXPECT_EQ(rows[2][2], std::to_string(frames));
  EXPECT_EQ(rows[2][3], std::to_string(labels.num_markers()));
  EXPECT_EQ(rows[2][4], "mm");
  EXPECT_EQ(rows[3][2], labels.marker_names[0]);
  EXPECT_EQ(rows[3][5], labels.marker_names[1]);
  EXPECT_EQ(rows[4][2], "X1");
  EXPECT_TRUE(rows[5].size() == 1 && rows[5][0].empty());
  const Eigen::Matrix3d y_up = BvhFromWorld("z");
  int64_t seen = 0, unseen = 0;
  for (int64_t r = 0; r < frames; ++r) {
    const auto& row = rows[6 + r];
    const int64_t t = r + 2;
    ASSERT_EQ(static_cast<int>(row.size()), 2 + 3 * labels.num_markers());
    EXPECT_EQ(row[0], std::to_string(labels.trial.frame_index[t] + 1));
    EXPECT_NEAR(Number(row[1]), labels.trial.frame_index[t] / labels.trial.frame_rate_hz, 1e-12);
    for (int m = 0; m < labels.num_markers(); ++m) {
      const Eigen::Vector3d p = labels.Position(t, m);
      if (!p.allFinite()) {
        ++unseen;
        for (int i = 0; i < 3; ++i) EXPECT_TRUE(row[2 + 3 * m + i].empty());
        continue;
      }
      ++seen;
      const Eigen::Vector3d expected = y_up * p * 1000;
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(Number(row[2 + 3 * m + i]), expected[i], 1e-9);
    }
  }
  EXPECT_GT(seen, 0);
  // Y-up: the vertical of the world (z) is the TRC's second column.
  const Eigen::Vector3d p = labels.Position(2, 0);
  if (p.allFinite()) {
    EXPECT_NEAR(Number(rows[6][3]), p.z() * 1000, 1e-9);
  }
  // An independent reader (formats/trc) reads the same markers and values.
  const TrcFile trc = ReadTrcFile(File("trial.trc"));
  EXPECT_EQ(trc.marker_names, labels.marker_names);
  ASSERT_EQ(trc.num_frames(), frames);
  EXPECT_EQ(trc.meters_per_unit, 1e-3);
  EXPECT_EQ(trc.data_rate_hz, labels.trial.frame_rate_hz);
  for (int r = 0; r < trc.num_frames(); ++r) {
    for (int m = 0; m < labels.num_markers(); ++m) {
      const Eigen::Vector3d expected = y_up * labels.Position(r + 2, m) * 1000;
      for (int i = 0; i < 3; ++i) {
        if (std::isnan(expected[i])) {
          EXPECT_TRUE(std::isnan(trc.X(r, m, i)));
        } else {
          EXPECT_NEAR(trc.X(r, m, i), expected[i], 1e-9);
        }
      }
    }
  }
  RecordProperty("unseen_marker_frames", static_cast<int>(unseen));
}

// C3D through formats/c3d's writer, read back with its reader: the labels'
// markers in millimetres in the file's own (Z-up) world, unseen ones missing.
TEST_F(ExportTest, C3dOfALabelsFile) {
  const LabelsData labels = ReadLabelsFile(File("trial.labels.h5"));
  const ExportSummary summary = Export("trial.labels.h5", "trial.c3d", "3:9");
  EXPECT_EQ(summary.format, ExportFormat::kC3d);
  EXPECT_EQ(summary.frames_written, 6);
  EXPECT_EQ(summary.columns, labels.num_markers());
  const C3dFile c3d = ReadC3dFile(File("trial.c3d"));
  EXPECT_EQ(c3d.labels, labels.marker_names);
  ASSERT_EQ(c3d.num_frames, 6);
  EXPECT_EQ(c3d.first_frame, labels.trial.frame_index[3] + 1);
  EXPECT_NEAR(c3d.frame_rate_hz, labels.trial.frame_rate_hz, 1e-4);
  EXPECT_EQ(c3d.units, "mm");
  double worst = 0;
  int missing = 0;
  for (int t = 0; t < 6; ++t) {
    for (int m = 0; m < labels.num_markers(); ++m) {
      const Eigen::Vector3d p = labels.Position(t + 3, m);
      for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(p[i])) {
          EXPECT_TRUE(std::isnan(c3d.X(t, m, i)));
          ++missing;
          continue;
        }
        worst = std::max(worst, std::abs(c3d.X(t, m, i) * c3d.meters_per_unit - p[i]));
      }
    }
  }
  EXPECT_LT(worst, 1e-6);  // float storage of millimetres
  test::ExpectInputError([] { Export("trial.pose.h5", "x.c3d"); });
}

TEST_F(ExportTest, CsvOfAPoseFileReadsBackExactly) {
  const PoseData pose = ReadPoseFile(File("trial.pose.h5"));
  const ExportSummary summary = Export("trial.pose.h5", "pose.csv");
  EXPECT_EQ(summary.columns, 2 + pose.num_coordinates() + 3);
  const auto rows = Split(ReadText(File("pose.csv")), ',');
  ASSERT_EQ(static_cast<int>(rows.size()), 1 + pose.num_frames);
  EXPECT_EQ(rows[0][0], "frame");
  EXPECT_EQ(rows[0][1], "time_s");
  for (int i = 0; i < pose.num_coordinates(); ++i) {
    EXPECT_EQ(rows[0][2 + i], pose.coordinate_names[i]);
  }
  EXPECT_EQ(rows[0].back(), "status");
  for (int t = 0; t < pose.num_frames; ++t) {
    EXPECT_EQ(rows[1 + t][0], std::to_string(pose.trial.frame_index[t]));
    for (int i = 0; i < pose.num_coordinates(); ++i) {
      EXPECT_EQ(Number(rows[1 + t][2 + i]), pose.Q(t)[i]);  // shortest exact form
    }
  }
}

TEST_F(ExportTest, CsvOfEveryOtherStageFile) {
  const LabelsData labels = ReadLabelsFile(File("trial.labels.h5"));
  Export("trial.labels.h5", "labels.csv", ":3");
  auto rows = Split(ReadText(File("labels.csv")), ',');
  ASSERT_EQ(rows.size(), 4u);
  ASSERT_EQ(static_cast<int>(rows[0].size()), 2 + 3 * labels.num_markers());
  EXPECT_EQ(rows[0][2], labels.marker_names[0] + "_x_m");
  EXPECT_EQ(rows[0][4], labels.marker_names[0] + "_z_m");
  for (int m = 0; m < labels.num_markers(); ++m) {
    const Eigen::Vector3d p = labels.Position(1, m);
    for (int i = 0; i < 3; ++i) {
      if (std::isfinite(p[i])) {
        EXPECT_EQ(Number(rows[2][2 + 3 * m + i]), p[i]);
      } else {
        EXPECT_TRUE(rows[2][2 + 3 * m + i].empty());
      }
    }
  }

  const PointsData points = ReadPointsFile(File("trial.m3d.h5"));
  Export("trial.m3d.h5", "points.csv");
  rows = Split(ReadText(File("points.csv")), ',');
  ASSERT_EQ(static_cast<int64_t>(rows.size()), 1 + points.num_frames());
  EXPECT_EQ(rows[0][2], "num_points");
  EXPECT_EQ(rows[0][3], "p1_x_m");
  for (int64_t t = 0; t < points.num_frames(); ++t) {
    const IndexRange range = points.Points(t);
    EXPECT_EQ(rows[1 + t][2], std::to_string(range.size()));
    if (range.size() > 0) {
      EXPECT_EQ(Number(rows[1 + t][3]), points.position[range.begin].x());
      EXPECT_EQ(Number(rows[1 + t][5]), points.position[range.begin].z());
    }
  }

  const CentroidsData centroids = ReadCentroidsFile(File("trial.c2d.h5"));
  Export("trial.c2d.h5", "centroids.csv", "1:2");
  rows = Split(ReadText(File("centroids.csv")), ',');
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0][2], centroids.camera_ids[0] + "_count");
  const auto first = centroids.Range(1, 0);
  EXPECT_EQ(rows[1][2], std::to_string(first.size()));
  if (!first.empty()) {
    EXPECT_EQ(rows[0][3], centroids.camera_ids[0] + "_1_x_px");
    EXPECT_EQ(Number(rows[1][3]), first[0].x);
    EXPECT_EQ(Number(rows[1][4]), first[0].y);
  }

  const ExportSummary frames = Export("trial.frames.h5", "frames.csv");
  EXPECT_EQ(frames.input_kind, "mc.frames");
  rows = Split(ReadText(File("frames.csv")), ',');
  EXPECT_EQ(static_cast<int64_t>(rows.size()), 1 + frames.frames_in_file);
  EXPECT_EQ(rows[0][2], centroids.camera_ids[0] + "_status");
  const FramesReader reader = FramesReader::Open(File("trial.frames.h5"));
  for (int64_t t = 0; t < reader.num_frames(); ++t) {
    EXPECT_EQ(rows[1 + t][2], std::to_string(static_cast<int>(reader.status(t, 0))));
    EXPECT_EQ(rows[1 + t][3], std::to_string(reader.device_timestamp_ns(t, 0)));
  }
}

TEST_F(ExportTest, InputKindsThatDoNotFitTheFormat) {
  InputError e = test::ExpectInputError([] { Export("trial.labels.h5", "x.bvh"); });
  EXPECT_CONTAINS(e.what(), "mc.labels");
  EXPECT_CONTAINS(e.what(), "BVH is made from a mc.pose file");
  e = test::ExpectInputError([] { Export("trial.pose.h5", "x.trc"); });
  EXPECT_CONTAINS(e.what(), "mc.pose");
  EXPECT_CONTAINS(e.what(), "TRC is made from a mc.labels file");
  e = test::ExpectInputError([] { Export("trial.c2d.h5", "x.c3d"); });
  EXPECT_CONTAINS(e.what(), "mc.centroids");
  EXPECT_CONTAINS(e.what(), "C3D is made from a mc.labels file");
  e = test::ExpectInputError([] { Export("trial.m3d.h5", "x.bvh"); });
  EXPECT_CONTAINS(e.what(), "mc.points");
  EXPECT_FALSE(std::filesystem::exists(File("x.bvh")));
  EXPECT_FALSE(std::filesystem::exists(File("x.trc")));
}

TEST_F(ExportTest, FramesOutsideTheFile) {
  const PoseData pose = ReadPoseFile(File("trial.pose.h5"));
  const std::string past = std::to_string(pose.num_frames + 1);
  InputError e = test::ExpectInputError([&] { Export("trial.pose.h5", "x.bvh", "0:" + past); });
  EXPECT_CONTAINS(e.what(), "--frames");
  EXPECT_CONTAINS(e.what(), std::to_string(pose.num_frames) + " frames");
  test::ExpectInputError([&] { Export("trial.pose.h5", "x.csv", past + ":"); });
}

TEST_F(ExportTest, OptionsAreValidated) {
  ExportOptions options;
  options.input_path = File("trial.pose.h5");
  options.output_path = File("x.bvh");
  EXPECT_NO_THROW(options.Validate());
  auto expect_usage = [&](auto change) {
    ExportOptions bad = options;
    change(bad);
    EXPECT_THROW(bad.Validate(), UsageError);
  };
  expect_usage([](ExportOptions& o) { o.output_path = "x.txt"; });
  expect_usage([](ExportOptions& o) { o.format = "fbx"; });
  expect_usage([](ExportOptions& o) {
    o.output_path = "x.c3d";
    o.units = "cm";
  });
  expect_usage([](ExportOptions& o) {
    o.output_path = "x.c3d";
    o.up = "y";
  });
  expect_usage([](ExportOptions& o) { o.rotation_order = "XYX"; });
  expect_usage([](ExportOptions& o) { o.units = "inch"; });
  expect_usage([](ExportOptions& o) { o.up = "x"; });
  expect_usage([](ExportOptions& o) { o.frames = "5"; });
  expect_usage([](ExportOptions& o) { o.frames = "5:5"; });
  expect_usage([](ExportOptions& o) { o.frames = "a:9"; });
  expect_usage([](ExportOptions& o) { o.frames = "-1:9"; });
  expect_usage([](ExportOptions& o) {
    o.output_path = "x.csv";
    o.units = "mm";
  });
  expect_usage([](ExportOptions& o) {
    o.output_path = "x.csv";
    o.up = "y";
  });
  ExportOptions named = options;
  named.output_path = File("x.txt");
  named.format = "csv";
  EXPECT_NO_THROW(named.Validate());
}

// The executable: exit codes 0 (done), 1 (bad input), 2 (usage).
TEST_F(ExportTest, CommandLine) {
  const std::string tool = test::ToolPath("mc-export");
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " is not built";
  test::CommandResult r =
      test::RunCommand(tool + " -q " + File("trial.pose.h5") + " -o " + File("cli.bvh") +
                       " --rotation-order XYZ --length-unit mm");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const BvhFile bvh = ReadBvhFile(File("cli.bvh"));
  EXPECT_EQ(bvh.joints[0].channels[3], BvhChannel::kXrotation);
  r = test::RunCommand(tool + " " + File("trial.labels.h5") + " -o " + File("cli2.bvh"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "mc.labels");
  r = test::RunCommand(tool + " " + File("trial.pose.h5") + " -o " + File("cli.bvh") + " --up w");
  EXPECT_EQ(r.exit_code, 2);
  r = test::RunCommand(tool + " --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_CONTAINS(r.out, "--rotation-order");
}

}  // namespace
}  // namespace mc
