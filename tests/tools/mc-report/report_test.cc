// mc-report in-process and as a tool: the page's sections and figures for a
// synthetic trial, sections that lack their data, and bad input (files of
// different trials, a non-stage file, usage errors): exit status, message,
// and no page written.

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "formats/stage/centroids_file.h"
#include "formats/stage/labels_file.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-report/report_test_trial.h"
#include "tools/mc-report/blob_writer.h"
#include "tools/mc-report/html_page.h"
#include "tools/mc-report/index_page.h"
#include "tools/mc-report/report.h"
#include "tools/mc-report/trial_figures.h"
#include "tools/mc-report/trial_inputs.h"

namespace mc {
namespace {

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// One trial for the whole suite: synthesising it is the slow part.
class ReportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    trial_ = new test::ReportTrial(test::SynthesizeReportTrial(*dir_, "walk", 1.0));
  }
  static void TearDownTestSuite() {
    delete trial_;
    delete dir_;
  }
  static test::TempDir* dir_;
  static test::ReportTrial* trial_;
};
test::TempDir* ReportTest::dir_ = nullptr;
test::ReportTrial* ReportTest::trial_ = nullptr;

TEST_F(ReportTest, FullTrialPageHasEverySectionAndOnlyItsOwnScriptEnds) {
  ReportOptions options;
  options.input_paths = {trial_->c2d, trial_->m3d, trial_->labels, trial_->pose};
  options.output_path = dir_->File("full.html");
  const ReportSummary summary = RunReport(options);
  EXPECT_EQ(summary.trial_name, "walk");
  EXPECT_EQ(summary.num_frames, 30);
  EXPECT_EQ(summary.num_markers, 40);
  EXPECT_EQ(summary.num_cameras, 10);
  EXPECT_TRUE(summary.missing.empty()) << summary.Report();

  const std::string page = test::ReadTextFile(options.output_path);
  EXPECT_EQ(static_cast<int64_t>(page.size()), summary.page_bytes);
  EXPECT_TRUE(page.starts_with("<!DOCTYPE html>"));
  EXPECT_EQ(Count(page, "data-missing"), 0);
  for (const char* plot :
       {"timeline", "label_residual", "ik_residual", "joint_angles", "centroids", "reprojection"}) {
    EXPECT_EQ(Count(page, std::string("data-plot=\"") + plot + "\""), 1) << plot;
  }
  for (const char* data : {"\"markers\":", "\"skeleton\":", "\"points\":", "\"cameras\":",
                           "\"volume\":", "\"coordinates\":", "\"centroid_counts\":"}) {
    EXPECT_NE(page.find(data), std::string::npos) << data;
  }
  // The data, the blob and the bundle (three.js included) end only where the
  // page ends them.
  EXPECT_EQ(Count(page, "</script>"), 3);
  EXPECT_NE(page.find("three"), std::string::npos);
  // Provenance: each file with its writer.
  EXPECT_EQ(Count(page, "mc-synth " + std::string("0.")), 4);
  EXPECT_LT(summary.compressed_data_bytes, summary.data_bytes);
}

TEST_F(ReportTest, FiguresMatchTheTrial) {
  const TrialInputs inputs =
      ReadTrialInputs({trial_->c2d, trial_->m3d, trial_->labels, trial_->pose});
  const TrialFigures figures = ComputeTrialFigures(inputs);
  ASSERT_EQ(figures.num_frames, 30);
  EXPECT_DOUBLE_EQ(figures.frame_rate_hz, 30);

  // % measured, counted here from the labels file's flags.
  const LabelsData labels = ReadLabelsFile(trial_->labels);
  const int64_t measured = std::count_if(labels.flags.begin(), labels.flags.end(),
                                         [](uint8_t f) { return f & kLabelMeasured; });
  EXPECT_DOUBLE_EQ(figures.measured_fraction, static_cast<double>(measured) / labels.flags.size());

  // The labels carry 2 mm noise per axis around the true pose (the tracking
  // pose): an RMS over 3D of 2 * sqrt(3) = 3.46 mm.
  std::vector<float> residual = figures.label_residual_mm;
  ASSERT_EQ(residual.size(), 30u);
  std::sort(residual.begin(), residual.end());
  EXPECT_NEAR(residual[15], 3.46, 0.5);

  // Centroid counts add up to the file's centroids; each camera's rays
  // reproject near their centroids (0.3 px noise, not a wrong camera).
  const CentroidsData centroids = ReadCentroidsFile(trial_->c2d);
  int64_t total = 0;
  for (const auto& camera : figures.centroid_counts) {
    for (int n : camera) total += n;
  }
  EXPECT_EQ(total, static_cast<int64_t>(centroids.centroids.size()));
  ASSERT_EQ(figures.camera_reprojection_rms_px.size(), 10u);
  for (int c = 0; c < 10; ++c) {
    EXPECT_GT(figures.camera_rays[c], 0) << figures.camera_ids[c];
    EXPECT_GT(figures.camera_reprojection_rms_px[c], 0.1) << figures.camera_ids[c];
    EXPECT_LT(figures.camera_reprojection_rms_px[c], 1.5) << figures.camera_ids[c];
  }
  EXPECT_TRUE(figures.missing.empty());
}

// A labels file made by hand: 3 markers, 10 frames, a dropped frame.
std::string HandMadeLabels(const test::TempDir& dir, const std::vector<std::string>& names) {
  LabelsData labels;
  labels.trial.frame_rate_hz = 100;
  labels.trial.frame_index = {0, 1, 2, 3, 4, 5, 6, 8, 9, 10};  // frame 7 dropped
  labels.marker_names = names;
  labels.num_frames = 10;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int t = 0; t < 10; ++t) {
    for (int m = 0; m < 3; ++m) {
      // A: always measured; B: predicted in 3-4, missing in 7; C: never seen.
      uint8_t flags = 0;
      if (m == 0) flags = kLabelMeasured;
      if (m == 1) flags = (t == 3 || t == 4) ? kLabelPredicted : t == 7 ? 0 : kLabelMeasured;
      for (int k = 0; k < 3; ++k) labels.position.push_back(flags ? 0.1 * m + 0.01 * t : nan);
      labels.confidence.push_back(flags ? 1.0f : std::numeric_limits<float>::quiet_NaN());
      labels.flags.push_back(flags);
      labels.point_index.push_back(-1);
    }
  }
  labels.unlabeled_offsets.assign(11, 0);
  const std::string path = dir.File("hand.labels.h5");
  Provenance provenance;
  provenance.notes = {"placement: placed by 'mean'", "warning: 12 points lay outside the volume"};
  provenance.creator = "report_test";
  WriteLabelsFile(path, labels, provenance);
  return path;
}

TEST(ReportFiguresTest, GapsWorstMarkersAndWarnings) {
  test::TempDir dir;
  const TrialInputs inputs = ReadTrialInputs({HandMadeLabels(dir, {"A", "B", "C"})});
  const TrialFigures figures = ComputeTrialFigures(inputs);
  ASSERT_EQ(figures.markers.size(), 3u);
  EXPECT_EQ(figures.markers[1].measured, 7);
  EXPECT_EQ(figures.markers[1].predicted, 2);
  EXPECT_EQ(figures.markers[1].missing, 1);
  EXPECT_EQ(figures.markers[1].gaps, 2);  // frames 3-4 and 7
  EXPECT_EQ(figures.markers[1].longest_gap, 2);
  EXPECT_EQ(figures.gaps, 2);
  EXPECT_DOUBLE_EQ(figures.measured_fraction, 17.0 / 30.0);
  EXPECT_DOUBLE_EQ(figures.predicted_fraction, 2.0 / 30.0);
  EXPECT_EQ(figures.worst_markers, (std::vector<int>{2, 1}));  // C, then B; A is complete
  EXPECT_EQ(figures.dropped_frames, 1);
  const auto has = [&](const std::string& text) {
    return std::any_of(figures.warnings.begin(), figures.warnings.end(),
                       [&](const std::string& w) { return w.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(has("marker C is never measured"));
  EXPECT_TRUE(has("1 frames dropped"));
  EXPECT_FALSE(has("marker A"));
  // A stage's own warnings come from its provenance notes; other notes do not warn.
  EXPECT_TRUE(has(": 12 points lay outside the volume"));
  EXPECT_FALSE(has("placement"));
  // No model in the file: no labeling residual, and it says why.
  EXPECT_NE(figures.missing.at(kSectionLabelResidual).find("subject model"), std::string::npos);
}

TEST(ReportFramesTest, AFramesFileGivesItsTrialAndProvenance) {
  test::TempDir dir;
  SynthOptions synth;
  synth.duration_s = 0.2;
  synth.frames_path = dir.File("short.frames.h5");
  synth.labels_path = dir.File("short.labels.h5");
  RunSynth(synth);
  ReportOptions options;
  options.input_paths = {synth.frames_path, synth.labels_path};
  options.output_path = dir.File("short.html");
  const ReportSummary summary = RunReport(options);
  EXPECT_EQ(summary.trial_name, "short");
  EXPECT_EQ(summary.num_frames, 6);
  const std::string page = test::ReadTextFile(options.output_path);
  EXPECT_NE(page.find("frames file (*.frames.h5, mc-record or mc-synth)"), std::string::npos);
  EXPECT_NE(page.find("\"markers\":"), std::string::npos);
}

TEST(ReportPageTest, MarkerNamesCannotBreakOutOfThePage) {
  test::TempDir dir;
  const std::string labels = HandMadeLabels(dir, {"A&B", "<!--", "</script><b>x"});
  ReportOptions options;
  options.input_paths = {labels};
  options.output_path = dir.File("names.html");
  RunReport(options);
  const std::string page = test::ReadTextFile(options.output_path);
  EXPECT_EQ(Count(page, "</script>"), 3);
  EXPECT_EQ(Count(page, "<!--"), 0);
  EXPECT_NE(page.find("\\u003c/script>\\u003cb>x"), std::string::npos);  // in the data JSON
  EXPECT_NE(page.find("&lt;/script&gt;&lt;b&gt;x"), std::string::npos);  // in the worst markers
}

TEST(ReportEncodingTest, Base64ZlibAndEscapes) {
  EXPECT_EQ(Base64Encode(""), "");
  EXPECT_EQ(Base64Encode("f"), "Zg==");
  EXPECT_EQ(Base64Encode("fo"), "Zm8=");
  EXPECT_EQ(Base64Encode("foo"), "Zm9v");
  EXPECT_EQ(Base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64Encode(std::string("\xff\x00\x80", 3)), "/wCA");

  std::string bytes;
  for (int i = 0; i < 100000; ++i) bytes += static_cast<char>((i * 7) % 13);
  const std::string packed = ZlibCompress(bytes);
  EXPECT_LT(packed.size(), bytes.size() / 10);
  std::string unpacked(bytes.size(), '\0');
  uLongf size = unpacked.size();
  ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(unpacked.data()), &size,
                       reinterpret_cast<const Bytef*>(packed.data()), packed.size()),
            Z_OK);
  EXPECT_EQ(unpacked, bytes);

  BlobWriter blob;
  const std::vector<uint8_t> one = {1, 2, 3};
  const std::vector<float> two = {1.5f};
  EXPECT_EQ(blob.Add(std::span<const uint8_t>(one)), "{\"o\":0,\"n\":3,\"t\":\"u8\"}");
  EXPECT_EQ(blob.Add(std::span<const float>(two)), "{\"o\":4,\"n\":1,\"t\":\"f32\"}");  // aligned
  EXPECT_EQ(blob.bytes().size(), 8u);

  EXPECT_EQ(HtmlEscape("a<b>&\"c\""), "a&lt;b&gt;&amp;&quot;c&quot;");
  EXPECT_EQ(ScriptEscape("x=\"</script>\";/<\\/a>/"), "x=\"<\\/script>\";/<\\/a>/");
  EXPECT_EQ(JsonScriptEscape("{\"a\":\"</x>\"}"), "{\"a\":\"\\u003c/x>\"}");
}

// ---- The tool: exit status, message, no page written.

std::string ReportCommand(const std::vector<std::string>& args) {
  std::string command = test::ToolPath("mc-report");
  for (const std::string& a : args) command += " '" + a + "'";
  return command;
}

TEST_F(ReportTest, SectionsWithoutTheirDataSayWhatIsMissing) {
  const std::string out = dir_->File("labels_only.html");
  const test::CommandResult run = test::RunCommand(ReportCommand({trial_->labels, "-o", out}));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("not drawn: skeleton: needs a pose file"), std::string::npos) << run.err;
  const std::string page = test::ReadTextFile(out);
  for (const char* section :
       {"skeleton", "ik_residual", "joint_angles", "centroids", "reprojection"}) {
    EXPECT_EQ(Count(page, std::string("data-missing=\"") + section + "\""), 1) << section;
  }
  EXPECT_NE(page.find("Not shown: needs a pose file (*.pose.h5, from mc-solve); none was given."),
            std::string::npos);
  // The rest renders: the markers, their timeline, the labeling residual.
  for (const char* plot : {"timeline", "label_residual"}) {
    EXPECT_EQ(Count(page, std::string("data-plot=\"") + plot + "\""), 1) << plot;
  }
  EXPECT_NE(page.find("\"markers\":"), std::string::npos);
  EXPECT_NE(page.find("\"cameras\":"),
            std::string::npos);  // the labels file carries the calibration
}

TEST_F(ReportTest, FilesOfDifferentTrialsAreRefused) {
  test::TempDir other_dir;
  const test::ReportTrial other = test::SynthesizeReportTrial(other_dir, "other", 2.0);
  const std::string out = dir_->File("mixed.html");
  const test::CommandResult run =
      test::RunCommand(ReportCommand({trial_->labels, other.pose, "-o", out}));
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_NE(run.err.find(other.pose + ": /frame_index: 60 frames, but " + trial_->labels +
                         " has 30: the files are of different trials"),
            std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("Fix: give stage files of one trial"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(ReportTest, NonStageFilesAreRefused) {
  const std::string text = dir_->File("notes.h5");
  test::WriteTextFile(text, "not an HDF5 file\n");
  const std::string out = dir_->File("bad.html");
  for (const std::string& input : {text, dir_->File("absent.labels.h5")}) {
    const test::CommandResult run =
        test::RunCommand(ReportCommand({trial_->labels, input, "-o", out}));
    EXPECT_EQ(run.exit_code, 1) << run.err;
    EXPECT_NE(run.err.find(input + ": "), std::string::npos) << run.err;
    EXPECT_FALSE(std::filesystem::exists(out));
    EXPECT_EQ(Count(run.err, "\n"), 1) << "one message line, no library noise:\n" << run.err;
  }
}

TEST_F(ReportTest, UsageErrorsExit2) {
  const std::string out = dir_->File("usage.html");
  EXPECT_EQ(test::RunCommand(ReportCommand({trial_->labels})).exit_code, 2);  // no -o
  const test::CommandResult twice =
      test::RunCommand(ReportCommand({trial_->labels, trial_->labels, "-o", out}));
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.err.find("give at most one file of each stage"), std::string::npos) << twice.err;
  EXPECT_EQ(test::RunCommand(ReportCommand({trial_->labels, "-o", trial_->labels})).exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(ReportTest, CalibrationReportJoinsTheCameraTable) {
  const std::string json = dir_->File("studio.report.json");
  test::WriteTextFile(json, R"({"format": "mc.calibration_report", "format_version": 1,
    "rms_px": 0.25, "future_member": {"a": 1},
    "cameras": [{"id": "cam01", "sightings": 600, "samples": 500, "outliers": 2, "rms_px": 0.21,
                 "coverage": 0.8, "ray_accuracy_mm": 0.31, "grid": [[1, 2]]},
                {"id": "cam02", "samples": 0, "rms_px": null, "coverage": 0},
                {"id": "camX", "samples": 10, "rms_px": 0.5, "coverage": 0.1}],
    "warnings": ["cam03 moved"]})");
  const std::string out = dir_->File("calibrated.html");
  const test::CommandResult run =
      test::RunCommand(ReportCommand({trial_->labels, "--calibration-report", json, "-o", out}));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string page = test::ReadTextFile(out);
  EXPECT_EQ(Count(page, "data-plot=\"calibration\""), 1);
  EXPECT_NE(page.find("<td>0.210</td><td>80 %</td><td>500</td><td>0.31</td>"), std::string::npos);
  EXPECT_NE(page.find("<td>–</td><td>0 %</td><td>0</td><td>–</td>"), std::string::npos);  // null
  EXPECT_EQ(Count(page, "not in the calibration report"), 8);  // cam03..cam10
  EXPECT_NE(page.find("calibration report: cam03 moved"), std::string::npos);
  EXPECT_NE(page.find("names camera camX, which the trial does not have"), std::string::npos);
  EXPECT_NE(page.find("\"calibration_report\":{\"rms_px\":[0.21,null,"), std::string::npos);

  // Not JSON, or another format: exit 1, the file named, nothing written.
  const std::string bad_out = dir_->File("calibrated_bad.html");
  const std::string broken = dir_->File("broken.json");
  test::WriteTextFile(broken, "{\"format\": \"mc.calibration_report\", \"cameras\": [\n");
  const std::string other = dir_->File("other.json");
  test::WriteTextFile(other, R"({"format": "mc.subject_report", "format_version": 1})");
  for (const std::string& input : {broken, other}) {
    const test::CommandResult bad = test::RunCommand(
        ReportCommand({trial_->labels, "--calibration-report", input, "-o", bad_out}));
    EXPECT_EQ(bad.exit_code, 1) << bad.err;
    EXPECT_NE(bad.err.find(input + ": "), std::string::npos) << bad.err;
    EXPECT_FALSE(std::filesystem::exists(bad_out));
  }
}

TEST_F(ReportTest, IndexListsEachReportWithItsFigures) {
  std::filesystem::create_directories(dir_->File("session/reports"));
  const std::string full = dir_->File("session/reports/walk.report.html");
  const std::string part = dir_->File("session/reports/part.report.html");
  ASSERT_EQ(test::RunCommand(ReportCommand({trial_->labels, trial_->pose, "-o", full})).exit_code,
            0);
  ASSERT_EQ(test::RunCommand(ReportCommand({trial_->m3d, "-o", part})).exit_code, 0);
  const std::map<std::string, std::string> fields = ReadReportSummaryLine(full);
  EXPECT_EQ(fields.at("trial"), "walk");
  EXPECT_EQ(fields.at("frames"), "30");
  EXPECT_EQ(fields.at("markers"), "40");
  EXPECT_EQ(fields.at("cameras"), "10");
  EXPECT_EQ(fields.at("failed_poses"), "0");

  const std::string index = dir_->File("session/index.html");
  const test::CommandResult run = test::RunCommand(
      ReportCommand({"--index", full, part, "-o", index, "--title", "Session <1>"}));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string page = test::ReadTextFile(index);
  EXPECT_NE(page.find("<a href=\"reports/walk.report.html\">walk</a></td><td>30</td><td>1.00</td>"
                      "<td>10</td><td>40</td>"),
            std::string::npos)
      << page;
  // A points file alone: no markers, no pose figures.
  EXPECT_NE(page.find("<a href=\"reports/walk.report.html\">"), std::string::npos);
  EXPECT_NE(page.find("<a href=\"reports/part.report.html\">walk</a></td><td>30</td><td>1.00</td>"
                      "<td>10</td><td>–</td><td>–</td>"),
            std::string::npos)
      << page;
  EXPECT_NE(page.find("<h1>Session &lt;1&gt;</h1>"), std::string::npos);

  // A page mc-report did not write: exit 1, the index not written.
  const std::string other = dir_->File("session/other.html");
  test::WriteTextFile(other, "<html><head><title>x</title></head></html>\n");
  const std::string index2 = dir_->File("session/index2.html");
  const test::CommandResult bad =
      test::RunCommand(ReportCommand({"--index", full, other, "-o", index2}));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find(other + ": <head>: no <meta name=\"mc-report-summary\">: not a page "
                                 "written by mc-report"),
            std::string::npos)
      << bad.err;
  EXPECT_FALSE(std::filesystem::exists(index2));
}

}  // namespace
}  // namespace mc
