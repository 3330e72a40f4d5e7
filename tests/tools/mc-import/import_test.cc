// mc-import: round trips labels -> C3D / TRC -> labels, the real files of
// ../shared/data through the tool, --as-points with its truth, BVH -> pose,
// and the command line's exit codes.

#include "tools/mc-import/import.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <set>

#include "core/util/error.h"
#include "core/util/statistics.h"
#include "formats/c3d/c3d.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/subject/bvh.h"
#include "formats/subject/model_file.h"
#include "formats/trc/trc.h"
#include "tests/support/bvh_clips.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

struct Sample {
  std::vector<std::string> names = {"LASI", "RASI", "LPSI", "RPSI", "C7"};
  int frames = 60;
  std::vector<double> position_m;
};

Sample MakeSample() {
  Sample s;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.8, 1.8);
  for (int k = 0; k < s.frames * 5 * 3; ++k) s.position_m.push_back(u(rng));
  for (int t : {0, 7, 8, 59}) {
    for (int a = 0; a < 3; ++a) s.position_m[(t * 5 + 2) * 3 + a] = std::nan("");
  }
  return s;
}

void ExpectSameFloats(const LabelsData& labels, const Sample& s) {
  ASSERT_EQ(labels.marker_names, s.names);
  ASSERT_EQ(labels.num_frames, s.frames);
  for (size_t k = 0; k < s.position_m.size(); ++k) {
    if (std::isnan(s.position_m[k])) {
      ASSERT_TRUE(std::isnan(labels.position[k])) << k;
      continue;
    }
    ASSERT_EQ(static_cast<float>(labels.position[k] * 1000),
              static_cast<float>(s.position_m[k] * 1000))
        << "the float millimetres of the files, value " << k;
  }
  for (int t = 0; t < s.frames; ++t) {
    for (int m = 0; m < 5; ++m) {
      const bool seen = !std::isnan(s.position_m[(t * 5 + m) * 3]);
      EXPECT_EQ(labels.flags[labels.Slot(t, m)], seen ? kLabelMeasured : 0);
      EXPECT_EQ(std::isnan(labels.confidence[labels.Slot(t, m)]), !seen);
      EXPECT_EQ(labels.point_index[labels.Slot(t, m)], -1);
    }
  }
}

int U16(const std::vector<uint8_t>& b, size_t at) { return b[at] | b[at + 1] << 8; }
float F32(const std::vector<uint8_t>& b, size_t at) {
  uint32_t bits = 0;
  for (int i = 0; i < 4; ++i) bits |= uint32_t{b[at + i]} << (8 * i);
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

LabelsData SampleLabels(const Sample& s) {
  LabelsData labels;
  labels.trial.frame_rate_hz = 100;
  for (int t = 0; t < s.frames; ++t) labels.trial.frame_index.push_back(t);
  labels.marker_names = s.names;
  labels.num_frames = s.frames;
  labels.position = s.position_m;
  const size_t slots = static_cast<size_t>(s.frames) * s.names.size();
  labels.confidence.assign(slots, 1.0f);
  labels.flags.assign(slots, kLabelMeasured);
  labels.point_index.assign(slots, -1);
  for (size_t k = 0; k < slots; ++k) {
    if (std::isnan(s.position_m[3 * k])) {
      labels.confidence[k] = std::nanf("");
      labels.flags[k] = 0;
    }
  }
  labels.unlabeled_offsets.assign(s.frames + 1, 0);
  return labels;
}

TEST(Import, McExportC3dFollowsTheSpecificationAndReadsBack) {
  const std::string exporter = test::ToolPath("mc-export");
  if (!std::filesystem::exists(exporter)) GTEST_SKIP() << exporter << " is not built";
  const Sample s = MakeSample();
  test::TempDir dir;
  Provenance provenance;
  provenance.creator = "test";
  WriteLabelsFile(dir.File("in.labels.h5"), SampleLabels(s), provenance);
  const test::CommandResult r = test::RunCommand(exporter + " " + dir.File("in.labels.h5") +
                                                 " -o " + dir.File("out.c3d") + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir.File("out.c3d"), std::ios::binary);
  const std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)),
                               std::istreambuf_iterator<char>());
  ASSERT_GE(b.size(), 1024u);
  // Header (C3D specification, block 1; words 1-based).
  const int parameter_block = b[0];
  EXPECT_GE(parameter_block, 2);
  EXPECT_EQ(b[1], 0x50);
  EXPECT_EQ(U16(b, 2), 5) << "word 2: points";
  EXPECT_EQ(U16(b, 4), 0) << "word 3: analog values per frame";
  EXPECT_EQ(U16(b, 6), 1) << "word 4: first frame (frame_index 0 + 1)";
  EXPECT_EQ(U16(b, 8), 60) << "word 5: last frame";
  EXPECT_EQ(F32(b, 12), -1.0f) << "words 7-8: scale (float storage)";
  const int data_start = U16(b, 16);
  EXPECT_EQ(F32(b, 20), 100.0f) << "words 11-12: frame rate";
  // Parameter section: block count and processor type.
  const size_t p = (parameter_block - 1) * 512;
  const int blocks = b[p + 2];
  EXPECT_EQ(b[p + 3], 84) << "Intel";
  EXPECT_GE(data_start, parameter_block + blocks);
  EXPECT_GE(b.size(), (data_start - 1) * 512 + 60 * 5 * 16u);
  EXPECT_EQ(b.size() % 512, 0u);
  // The parameters, field by field.
  const C3dFile c3d = ParseC3d(b, "out.c3d");
  EXPECT_TRUE(c3d.warnings.empty()) << c3d.warnings.front();
  EXPECT_EQ(c3d.processor, C3dProcessor::kIntel);
  EXPECT_EQ(c3d.Find("POINT", "USED")->ints, std::vector<int>{5});
  EXPECT_EQ(c3d.Find("POINT", "DATA_START")->ints, std::vector<int>{data_start});
  EXPECT_EQ(c3d.Find("POINT", "SCALE")->floats, std::vector<float>{-1});
  EXPECT_EQ(c3d.Find("POINT", "RATE")->floats, std::vector<float>{100});
  EXPECT_EQ(c3d.Find("POINT", "UNITS")->Strings(), std::vector<std::string>{"mm"});
  EXPECT_EQ(c3d.Find("POINT", "LABELS")->Strings(), s.names);
  // And mc-import reads it back to the same float millimetres.
  ImportOptions options;
  options.input_path = dir.File("out.c3d");
  options.output_path = dir.File("back.labels.h5");
  RunImport(options);
  const LabelsData back = ReadLabelsFile(options.output_path);
  ExpectSameFloats(back, s);
  EXPECT_EQ(back.trial.frame_index.front(), 1);
}

TEST(Import, McExportTrcReadsBack) {
  const std::string exporter = test::ToolPath("mc-export");
  if (!std::filesystem::exists(exporter)) GTEST_SKIP() << exporter << " is not built";
  const Sample s = MakeSample();
  test::TempDir dir;
  Provenance provenance;
  provenance.creator = "test";
  WriteLabelsFile(dir.File("in.labels.h5"), SampleLabels(s), provenance);
  const test::CommandResult r = test::RunCommand(exporter + " " + dir.File("in.labels.h5") +
                                                 " -o " + dir.File("out.trc") + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ImportOptions options;
  options.input_path = dir.File("out.trc");
  options.output_path = dir.File("back.labels.h5");
  RunImport(options);
  const LabelsData back = ReadLabelsFile(options.output_path);
  ExpectSameFloats(back, s);
  EXPECT_EQ(back.trial.frame_rate_hz, 100);
}

TEST(Import, TrcFilesAreYUpAndTurnIntoTheZUpWorld) {
  MC_REQUIRE_SHARED_DATA("trc-conformance/exampleFormat.trc");
  test::TempDir dir;
  ImportOptions options;
  options.input_path = shared_path.string();
  options.output_path = dir.File("e.labels.h5");
  RunImport(options);
  const LabelsData labels = ReadLabelsFile(options.output_path);
  // marker2 in frame 1 is (-0.152, 0.245, -1.71) m, Y-up: world (x, -z, y).
  EXPECT_EQ(labels.Position(0, 1), Eigen::Vector3d(-0.152, 1.71, 0.245));
  EXPECT_TRUE(std::isnan(labels.Position(0, 0).x()));
  EXPECT_TRUE(std::isnan(labels.Position(2, 1).z()));
  options.file_up = "z";
  RunImport(options);
  EXPECT_EQ(ReadLabelsFile(options.output_path).Position(0, 1),
            Eigen::Vector3d(-0.152, 0.245, -1.71));
}

TEST(Import, McEvalScoresTheImportedPointsAgainstTheirOriginalLabels) {
  MC_REQUIRE_SHARED_DATA("markers/cmu_85_02.c3d");
  const std::string eval = test::ToolPath("mc-eval");
  if (!std::filesystem::exists(eval)) GTEST_SKIP() << eval << " is not built";
  test::TempDir dir;
  ImportOptions options;
  options.input_path = shared_path.string();
  options.as_points = true;
  options.shuffle = true;
  options.output_path = dir.File("p.m3d.h5");
  RunImport(options);
  test::CommandResult r = test::RunCommand(eval + " " + options.output_path + " --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "\"kind\": \"points\"");
  options.as_points = options.shuffle = false;
  options.output_path = dir.File("a.labels.h5");
  RunImport(options);
  r = test::RunCommand(eval + " " + options.output_path + " --against " + options.output_path +
                       " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "same 100.0 %");
}

TEST(Import, LabelsThroughC3dComeBackAsTheSameFloats) {
  const Sample s = MakeSample();
  test::TempDir dir;
  C3dWriteData c3d;
  c3d.labels = s.names;
  c3d.num_frames = s.frames;
  c3d.frame_rate_hz = 120;
  c3d.first_frame = 10;
  c3d.position_m = s.position_m;
  WriteC3dFile(dir.File("t.c3d"), c3d);
  ImportOptions options;
  options.input_path = dir.File("t.c3d");
  options.output_path = dir.File("t.labels.h5");
  options.command_line = "mc-import t.c3d -o t.labels.h5";
  const ImportSummary summary = RunImport(options);
  EXPECT_EQ(summary.output_kind, "labels");
  EXPECT_EQ(summary.missing_samples, 4);
  const LabelsData labels = ReadLabelsFile(options.output_path);
  ExpectSameFloats(labels, s);
  EXPECT_EQ(labels.trial.frame_rate_hz, 120);
  EXPECT_EQ(labels.trial.frame_index.front(), 10);
  EXPECT_EQ(labels.trial.frame_index.back(), 69);
  const Provenance provenance = ReadProvenance(options.output_path);
  EXPECT_EQ(provenance.creator, "mc-import");
  EXPECT_EQ(provenance.inputs, std::vector<std::string>{options.input_path});
  EXPECT_EQ(provenance.command_line, options.command_line);
}

TEST(Import, LabelsThroughTrcComeBackAsTheSameValues) {
  const Sample s = MakeSample();
  test::TempDir dir;
  TrcWriteData trc;
  trc.marker_names = s.names;
  trc.num_frames = s.frames;
  trc.frame_rate_hz = 60;
  trc.first_frame = 3;
  trc.position_m = s.position_m;
  WriteTrcFile(dir.File("t.trc"), trc);
  ImportOptions options;
  options.input_path = dir.File("t.trc");
  options.output_path = dir.File("t.labels.h5");
  options.file_up = "z";  // written as it is by TrcText, not Y-up
  RunImport(options);
  const LabelsData labels = ReadLabelsFile(options.output_path);
  ExpectSameFloats(labels, s);
  for (size_t k = 0; k < s.position_m.size(); ++k) {
    if (!std::isnan(s.position_m[k])) ASSERT_NEAR(labels.position[k], s.position_m[k], 1e-15);
  }
  EXPECT_EQ(labels.trial.frame_rate_hz, 60);
  EXPECT_EQ(labels.trial.frame_index.front(), 3);
}

TEST(Import, PlugInGaitWalkKeepsTheMarkersInMetresAndLeavesModelOutputsOut) {
  MC_REQUIRE_SHARED_DATA("markers/PiG_Motion-FlatFoot-Full.c3d");
  test::TempDir dir;
  ImportOptions options;
  options.input_path = shared_path.string();
  options.output_path = dir.File("pig.labels.h5");
  const ImportSummary summary = RunImport(options);
  EXPECT_EQ(summary.num_markers, 35);
  EXPECT_EQ(summary.left_out.size(), 193u - 35u);
  const LabelsData labels = ReadLabelsFile(options.output_path);
  EXPECT_EQ(labels.trial.frame_index.front(), 148) << "the C3D's first frame";
  EXPECT_EQ(labels.trial.frame_rate_hz, 100);
  EXPECT_EQ(labels.marker_names[0], "RFHD");
  const C3dFile c3d = ReadC3dFile(options.input_path);
  EXPECT_DOUBLE_EQ(labels.Position(0, 0).x(), c3d.X(0, 0, 0) / 1000);
  EXPECT_NEAR(labels.Position(0, 0).x(), -1.7986875, 1e-9);
  EXPECT_EQ(summary.missing_samples, 30);

  options.keep_non_markers = true;
  options.output_path = dir.File("all.labels.h5");
  EXPECT_EQ(RunImport(options).num_markers, 193);
}

TEST(Import, EveryConformanceFileImports) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance");
  test::TempDir dir;
  int imported = 0;
  for (const auto& folder : {shared_path, shared_path.parent_path() / "trc-conformance",
                             shared_path.parent_path() / "markers"}) {
    if (!std::filesystem::exists(folder)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
      SCOPED_TRACE(entry.path().string());
      ImportOptions options;
      options.input_path = entry.path().string();
      options.output_path = dir.File("x.labels.h5");
      const ImportSummary summary = RunImport(options);
      const LabelsData labels = ReadLabelsFile(options.output_path);
      EXPECT_EQ(labels.num_frames, summary.num_frames);
      EXPECT_GT(labels.num_markers() + labels.unlabeled_position.size(), 0u);
      // Metres, not millimetres: the median coordinate of a human-sized
      // capture is well under 10 m (sample24 has outliers above 100 m).
      std::vector<double> values;
      for (double v : labels.position) {
        if (!std::isnan(v)) values.push_back(std::abs(v));
      }
      if (!values.empty()) EXPECT_LT(Median(values), 10.0);
      ++imported;
    }
  }
  EXPECT_EQ(imported, 21 + 8 + 3);
}

TEST(Import, DuplicateLabelsAreRenamedAndPrefixesStripped) {
  MC_REQUIRE_SHARED_DATA("c3d-conformance/c3dorg_sample28_dynamic.C3D");
  test::TempDir dir;
  ImportOptions options;
  options.input_path = shared_path.string();
  options.output_path = dir.File("d.labels.h5");
  const ImportSummary summary = RunImport(options);
  const LabelsData labels = ReadLabelsFile(options.output_path);
  const std::set<std::string> names(labels.marker_names.begin(), labels.marker_names.end());
  EXPECT_EQ(names.size(), labels.marker_names.size());
  EXPECT_TRUE(names.count("c7") && names.count("c7_2"));
  bool warned = false;
  for (const std::string& w : summary.warnings)
    warned |= w.find("'c7' is repeated") != std::string::npos;
  EXPECT_TRUE(warned);

  const std::filesystem::path cmu =
      shared_path.parent_path().parent_path() / "markers/cmu_85_02.c3d";
  if (!std::filesystem::exists(cmu)) return;
  options.input_path = cmu.string();
  options.strip_subject_prefix = true;
  RunImport(options);
  EXPECT_EQ(ReadLabelsFile(options.output_path).marker_names[0], "LFWT");
}

TEST(Import, AsPointsDropsLabelsShufflesWithTheSeedAndKeepsTheTruth) {
  MC_REQUIRE_SHARED_DATA("markers/cmu_85_02.c3d");
  test::TempDir dir;
  ImportOptions options;
  options.input_path = shared_path.string();
  options.as_points = true;
  options.output_path = dir.File("plain.m3d.h5");
  RunImport(options);
  options.shuffle = true;
  options.seed = 42;
  options.output_path = dir.File("a.m3d.h5");
  RunImport(options);
  options.output_path = dir.File("b.m3d.h5");
  RunImport(options);
  options.seed = 43;
  options.output_path = dir.File("c.m3d.h5");
  RunImport(options);
  const PointsData plain = ReadPointsFile(dir.File("plain.m3d.h5"));
  const PointsData a = ReadPointsFile(dir.File("a.m3d.h5"));
  const PointsData b = ReadPointsFile(dir.File("b.m3d.h5"));
  const PointsData c = ReadPointsFile(dir.File("c.m3d.h5"));
  ASSERT_EQ(plain.num_frames(), 810);
  EXPECT_EQ(plain.num_points(), 810 * 41) << "cmu_85_02 has no gaps";
  EXPECT_EQ(a.offsets, plain.offsets);
  EXPECT_EQ(a.position, b.position) << "same seed, same order";
  EXPECT_NE(a.position, c.position);
  EXPECT_NE(a.position, plain.position);
  const std::optional<TruthData> truth = ReadTruth(dir.File("a.m3d.h5"));
  ASSERT_TRUE(truth.has_value());
  ASSERT_EQ(truth->point_marker.size(), static_cast<size_t>(a.num_points()));
  EXPECT_EQ(truth->marker_names.size(), 41u);
  for (int64_t t = 0; t < a.num_frames(); ++t) {
    std::set<int32_t> markers;
    for (int64_t p = a.offsets[t]; p < a.offsets[t + 1]; ++p) {
      const int32_t m = truth->point_marker[p];
      markers.insert(m);
      const double* x = &truth->marker_position[(t * 41 + m) * 3];
      ASSERT_EQ(a.position[p], Eigen::Vector3d(x[0], x[1], x[2])) << "point " << p;
    }
    ASSERT_EQ(markers.size(), 41u) << "each marker once in frame " << t;
  }
}

// A sample C3D file of `markers` markers on a 1 m ring over `frames` frames,
// no gaps; returns its path.
std::string WriteRingC3d(const test::TempDir& dir, int markers, int frames) {
  C3dWriteData c3d;
  for (int m = 0; m < markers; ++m) c3d.labels.push_back("M" + std::to_string(m));
  c3d.num_frames = frames;
  c3d.frame_rate_hz = 100;
  for (int t = 0; t < frames; ++t) {
    for (int m = 0; m < markers; ++m) {
      const double angle = 2 * M_PI * m / markers + 0.01 * t;
      c3d.position_m.insert(c3d.position_m.end(), {std::cos(angle), std::sin(angle), 1.0});
    }
  }
  const std::vector<uint8_t> bytes = C3dBytes(c3d);
  const std::string path = dir.File("ring.c3d");
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  return path;
}

TEST(Import, AsPointsDropsAndAddsGhostsWithTheSeedAndTheTruthSaysWhich) {
  test::TempDir dir;
  const int markers = 40, frames = 500;
  ImportOptions options;
  options.input_path = WriteRingC3d(dir, markers, frames);
  options.as_points = options.shuffle = true;
  options.seed = 5;
  options.output_path = dir.File("shuffled.m3d.h5");
  RunImport(options);
  options.drop_fraction = 0.05;
  options.ghost_fraction = 0.03;
  options.output_path = dir.File("a.m3d.h5");
  const ImportSummary summary = RunImport(options);
  options.output_path = dir.File("b.m3d.h5");
  RunImport(options);
  const PointsData a = ReadPointsFile(dir.File("a.m3d.h5"));
  EXPECT_EQ(a.position, ReadPointsFile(dir.File("b.m3d.h5")).position) << "same seed, same points";
  const std::optional<TruthData> truth = ReadTruth(dir.File("a.m3d.h5"));
  ASSERT_TRUE(truth.has_value());
  ASSERT_EQ(truth->point_marker.size(), static_cast<size_t>(a.num_points()));

  const int64_t all = int64_t{markers} * frames;
  int64_t kept = 0, ghosts = 0, hidden = 0;
  for (int64_t t = 0; t < a.num_frames(); ++t) {
    std::set<int32_t> present;
    const int64_t kept_before = kept;
    for (int64_t p = a.offsets[t]; p < a.offsets[t + 1]; ++p) {
      const int32_t m = truth->point_marker[p];
      if (m == kTruthGhost) {
        ++ghosts;  // inside the ring's box (radius 1, z = 1) grown by 0.3 m
        EXPECT_LE(a.position[p].head<2>().cwiseAbs().maxCoeff(), 1.3 + 1e-9);
        EXPECT_NEAR(a.position[p].z(), 1.0, 0.3 + 1e-9);
        continue;
      }
      ++kept;
      present.insert(m);
      const double* x = &truth->marker_position[(t * markers + m) * 3];
      ASSERT_EQ(a.position[p], Eigen::Vector3d(x[0], x[1], x[2])) << "point " << p;
    }
    EXPECT_EQ(present.size(), static_cast<size_t>(kept - kept_before))
        << "each kept marker once in frame " << t;
    for (int m = 0; m < markers; ++m) {
      // A dropped marker is not visible in the truth (NaN), as mc-eval counts it.
      const bool visible = !std::isnan(truth->marker_position[(t * markers + m) * 3]);
      EXPECT_EQ(visible, present.count(m) == 1) << "frame " << t << " marker " << m;
      hidden += !visible;
    }
  }
  EXPECT_EQ(summary.dropped_points, all - kept);
  EXPECT_EQ(summary.ghost_points, ghosts);
  EXPECT_EQ(hidden, all - kept);
  // 20,000 points: the binomial SDs are 0.15 % (drops) and 0.12 % (ghosts).
  EXPECT_NEAR(static_cast<double>(all - kept) / all, 0.05, 0.006);
  EXPECT_NEAR(static_cast<double>(ghosts) / kept, 0.03, 0.005);
  // The drops and ghosts have their own stream: without them the same seed
  // shuffles the same way, so adding damage leaves a seed's other draws alone.
  const PointsData shuffled = ReadPointsFile(dir.File("shuffled.m3d.h5"));
  EXPECT_EQ(shuffled.num_points(), all);
  EXPECT_NE(shuffled.position, a.position);
}

TEST(Import, BvhBecomesAPoseWithItsSkeletonAsTheModel) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_01.bvh");
  test::TempDir dir;
  ImportOptions options;
  options.input_path = shared_path.string();
  options.output_path = dir.File("m.pose.h5");
  options.bvh_meters_per_unit = 0.056444;
  const ImportSummary summary = RunImport(options);
  EXPECT_EQ(summary.output_kind, "pose");
  const PoseData pose = ReadPoseFile(options.output_path);
  const BvhFile bvh = ReadBvhFile(options.input_path);
  BvhImportOptions bvh_options;
  bvh_options.meters_per_unit = 0.056444;
  const Model model = ModelFromBvh(bvh, bvh_options);
  const Eigen::MatrixXd q = PoseFromBvhMotion(bvh, model, 0.056444);
  ASSERT_EQ(pose.num_frames, bvh.num_frames);
  ASSERT_EQ(pose.num_coordinates(), model.num_dof());
  EXPECT_NEAR(pose.trial.frame_rate_hz, 1.0 / bvh.frame_time_s, 1e-9);
  for (int t = 0; t < pose.num_frames; t += 97) {
    for (int d = 0; d < model.num_dof(); ++d) ASSERT_EQ(pose.Q(t)[d], q(t, d));
  }
  const Model stored = ParseModelYaml(pose.trial.model_yaml, "/model");
  ASSERT_EQ(stored.num_dof(), model.num_dof());
  for (int d = 0; d < model.num_dof(); ++d) EXPECT_EQ(pose.coordinate_names[d], stored.dof(d).name);
}

// The damaged recording: a real C3D cut inside frame 30 (29 complete
// frames of 810). mc-import refuses it and points to --allow-truncated, which
// gives those 29 frames, equal to the whole file's, and says 781 are missing.
TEST(Import, TruncatedC3dGivesItsCompleteFramesWithAllowTruncated) {
  MC_REQUIRE_SHARED_DATA("markers/cmu_85_02.c3d");
  const std::string tool = test::ToolPath("mc-import");
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " is not built";
  test::TempDir dir;
  std::ifstream in(shared_path, std::ios::binary);
  const std::vector<char> whole((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  const C3dFile full = ReadC3dFile(shared_path.string());
  const int64_t frame_bytes =
      (full.num_points * 4 + int64_t{full.header_analog_per_frame}) * (full.float_storage ? 4 : 2);
  const int64_t length = (full.data_start - 1) * int64_t{512} + 29 * frame_bytes + 7;
  const std::string cut = dir.File("cut.c3d");
  std::ofstream(cut, std::ios::binary).write(whole.data(), length);

  const test::CommandResult refused =
      test::RunCommand(tool + " " + cut + " -o " + dir.File("a.labels.h5"));
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_CONTAINS(refused.err, "29 of 810 frames are complete");
  EXPECT_CONTAINS(refused.err, "--allow-truncated");
  EXPECT_FALSE(std::filesystem::exists(dir.File("a.labels.h5")));

  const test::CommandResult r =
      test::RunCommand(tool + " " + cut + " --allow-truncated -o " + dir.File("b.labels.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "read the 29 complete frames, 781 frames are missing");
  const LabelsData labels = ReadLabelsFile(dir.File("b.labels.h5"));
  ASSERT_EQ(labels.num_frames, 29);
  ImportOptions options;
  options.input_path = shared_path.string();
  options.output_path = dir.File("whole.labels.h5");
  RunImport(options);
  const LabelsData reference = ReadLabelsFile(options.output_path);
  ASSERT_EQ(labels.marker_names, reference.marker_names);
  for (size_t k = 0; k < labels.position.size(); ++k) {
    ASSERT_TRUE(labels.position[k] == reference.position[k] ||
                (std::isnan(labels.position[k]) && std::isnan(reference.position[k])));
  }
  options.input_path = "x.trc";
  options.allow_truncated = true;
  EXPECT_THROW(options.Validate(), UsageError);
}

// A BVH whose body motion is in a child Hips under a static root: the pose
// file reproduces it (Hips gets translation coordinates), mc-import says so
// once, and mc-export --rotation-only warns of what it drops.
TEST(Import, BvhPositionChannelsBelowTheRootThroughTheTools) {
  const std::string tool = test::ToolPath("mc-import");
  const std::string exporter = test::ToolPath("mc-export");
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " is not built";
  if (!std::filesystem::exists(exporter)) GTEST_SKIP() << exporter << " is not built";
  test::TempDir dir;
  test::WriteTextFile(dir.File("clip.bvh"),
                      test::MakeBvhClip(test::BvhClipLayout::kGameStudio, 30));
  const test::CommandResult r =
      test::RunCommand(tool + " " + dir.File("clip.bvh") + " -o " + dir.File("clip.pose.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "5 joints below the root have animated position channels");
  EXPECT_CONTAINS(r.err, "11 joints have position channels that are constant");
  const PoseData pose = ReadPoseFile(dir.File("clip.pose.h5"));
  const Model model = ParseModelYaml(pose.trial.model_yaml, "/model");
  EXPECT_EQ(model.link(model.FindLink("Hips")).joint.type, JointType::kFree);
  EXPECT_EQ(model.link(model.FindLink("LeftArm")).joint.type, JointType::kBall);

  const test::CommandResult dropped = test::RunCommand(
      exporter + " " + dir.File("clip.pose.h5") + " --rotation-only -o " + dir.File("rot.bvh"));
  ASSERT_EQ(dropped.exit_code, 0) << dropped.err;
  EXPECT_CONTAINS(dropped.err, "--rotation-only drops the translation of 5 joints");
  const test::CommandResult kept =
      test::RunCommand(exporter + " " + dir.File("clip.pose.h5") + " -o " + dir.File("back.bvh"));
  ASSERT_EQ(kept.exit_code, 0) << kept.err;
  EXPECT_EQ(kept.err.find("drops"), std::string::npos) << kept.err;
  const BvhFile back = ReadBvhFile(dir.File("back.bvh"));
  EXPECT_EQ(back.num_channels, 6 + 3 * 16 + 3 * 5);
}

TEST(Import, OptionsAreValidated) {
  ImportOptions options;
  EXPECT_THROW(options.Validate(), UsageError);
  options.input_path = "a.c3d";
  EXPECT_THROW(options.Validate(), UsageError);
  options.output_path = "a.labels.h5";
  EXPECT_NO_THROW(options.Validate());
  options.shuffle = true;
  EXPECT_THROW(options.Validate(), UsageError);
  options.as_points = true;
  EXPECT_NO_THROW(options.Validate());
  options.input_path = "a.bvh";
  EXPECT_THROW(options.Validate(), UsageError);
  options.input_path = "a.txt";
  options.as_points = options.shuffle = false;
  EXPECT_THROW(options.Validate(), UsageError);
  options.input_path = "A.C3D";
  options.file_up = "x";
  EXPECT_THROW(options.Validate(), UsageError);
  options.file_up = "y";
  EXPECT_NO_THROW(options.Validate());
  options.bvh_meters_per_unit = -1;
  EXPECT_THROW(options.Validate(), UsageError);
  options.bvh_meters_per_unit = 0.01;
  options.drop_fraction = 0.05;
  EXPECT_THROW(options.Validate(), UsageError) << "drops need --as-points";
  options.as_points = true;
  EXPECT_NO_THROW(options.Validate());
  options.drop_fraction = 1;
  EXPECT_THROW(options.Validate(), UsageError);
  options.drop_fraction = 0;
  options.ghost_fraction = -0.1;
  EXPECT_THROW(options.Validate(), UsageError);
  options.ghost_fraction = std::nan("");
  EXPECT_THROW(options.Validate(), UsageError);
  options.ghost_fraction = 0.03;
  options.ghost_margin_m = -1;
  EXPECT_THROW(options.Validate(), UsageError);
}

TEST(Import, TheExecutableMapsExitCodesAndLeavesNothingOnFailure) {
  const std::string tool = test::ToolPath("mc-import");
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " is not built";
  test::TempDir dir;
  const Sample s = MakeSample();
  C3dWriteData c3d;
  c3d.labels = s.names;
  c3d.num_frames = s.frames;
  c3d.frame_rate_hz = 100;
  c3d.position_m = s.position_m;
  const std::vector<uint8_t> bytes = C3dBytes(c3d);
  {
    std::ofstream out(dir.File("ok.c3d"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    std::ofstream cut(dir.File("cut.c3d"), std::ios::binary);
    cut.write(reinterpret_cast<const char*>(bytes.data()), bytes.size() - 1000);
  }
  test::CommandResult r =
      test::RunCommand(tool + " " + dir.File("ok.c3d") + " -o " + dir.File("ok.labels.h5"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_CONTAINS(r.err, "c3d -> labels file, 60 frames at 100 Hz, 5 markers");
  EXPECT_EQ(ReadProvenance(dir.File("ok.labels.h5")).command_line.rfind(tool, 0), 0u);

  r = test::RunCommand(tool + " " + dir.File("cut.c3d") + " -o " + dir.File("cut.labels.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, dir.File("cut.c3d") + ": frame ");
  EXPECT_CONTAINS(r.err, "truncated");
  EXPECT_FALSE(std::filesystem::exists(dir.File("cut.labels.h5")));

  r = test::RunCommand(tool + " " + dir.File("ok.c3d") + " -o " + dir.File("x.labels.h5") +
                       " --shuffle");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_CONTAINS(r.err, "--shuffle needs --as-points");
  r = test::RunCommand(tool + " " + dir.File("ok.c3d") + " -o " + dir.File("x.m3d.h5") +
                       " --as-points --drop-fraction 1.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_CONTAINS(r.err, "--drop-fraction must be in [0, 1)");
  EXPECT_FALSE(std::filesystem::exists(dir.File("x.m3d.h5")));
  r = test::RunCommand(tool + " " + dir.File("ok.c3d") + " -o " + dir.File("x.m3d.h5") +
                       " --as-points --drop-fraction 0.1 --ghost-fraction 0.1 --seed 3");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.err, "points dropped");
  EXPECT_EQ(test::RunCommand(tool + " --help").exit_code, 0);
  EXPECT_EQ(test::RunCommand(tool + " --version").exit_code, 0);
}

}  // namespace
}  // namespace mc
