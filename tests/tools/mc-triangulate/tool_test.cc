// mc-triangulate as users run it: the executable on mc-synth's files, what it
// writes, what it carries forward, and its errors and exit codes.

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "formats/calibration/calibration_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/truth.h"
#include "mocap/version.h"
#include "tests/support/refilter_dataset.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

class TriangulateToolTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    c2d_ = dir_->File("t.c2d.h5");
    const test::CommandResult r = test::RunCommand(
        test::ToolPath("mc-synth") + " -q --duration-s 2 --seed 21 --ghosts 0.02 " +
        "--missing-camera-frames 0.05 --centroids-out " + c2d_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static test::CommandResult Triangulate(const std::string& args) {
    return test::RunCommand(test::ToolPath("mc-triangulate") + " " + args);
  }
  std::string File(const std::string& name) const { return dir_->File(name); }

  // Writes the input's calibration, changed by `edit`, to `name`.
  template <typename Edit>
  std::string EditedCalibration(const std::string& name, const Edit& edit) {
    Calibration calibration =
        ParseCalibrationYaml(ReadCentroidsFile(c2d_).trial.calibration_yaml, c2d_);
    edit(&calibration);
    const std::string path = File(name);
    WriteCalibrationFile(path, calibration);
    return path;
  }

  static test::TempDir* dir_;
  static std::string c2d_;
};

test::TempDir* TriangulateToolTest::dir_ = nullptr;
std::string TriangulateToolTest::c2d_;

void ExpectSamePoints(const PointsData& a, const PointsData& b) {
  EXPECT_EQ(a.offsets, b.offsets);
  ASSERT_EQ(a.position.size(), b.position.size());
  for (size_t i = 0; i < a.position.size(); ++i) EXPECT_EQ(a.position[i], b.position[i]) << i;
  EXPECT_EQ(a.residual_px, b.residual_px);
  EXPECT_EQ(a.ray_distance_m, b.ray_distance_m);
  EXPECT_EQ(a.ray_offsets, b.ray_offsets);
  EXPECT_EQ(a.ray_camera, b.ray_camera);
  EXPECT_EQ(a.ray_centroid, b.ray_centroid);
}

TEST_F(TriangulateToolTest, WritesPointsThatCarryTheTrialForward) {
  const std::string out = File("carry.m3d.h5");
  const test::CommandResult r = Triangulate(c2d_ + " -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << "stdout is for data only: " << r.out;
  EXPECT_NE(r.err.find("mc-triangulate: 60 frames"), std::string::npos) << r.err;

  const CentroidsData c2d = ReadCentroidsFile(c2d_);
  const PointsData m3d = ReadPointsFile(out);
  EXPECT_EQ(m3d.trial.frame_index, c2d.trial.frame_index);
  EXPECT_EQ(m3d.trial.frame_rate_hz, c2d.trial.frame_rate_hz);
  EXPECT_EQ(m3d.trial.model_yaml, c2d.trial.model_yaml);
  EXPECT_FALSE(m3d.trial.model_yaml.empty());
  EXPECT_EQ(m3d.trial.calibration_yaml, c2d.trial.calibration_yaml);
  EXPECT_EQ(m3d.camera_ids, c2d.camera_ids);
  EXPECT_FALSE(ReadTruth(out).has_value()) << "a stage writes no truth";

  const Provenance provenance = ReadProvenance(out);
  EXPECT_EQ(provenance.creator, "mc-triangulate");
  EXPECT_EQ(provenance.creator_version, kVersion);
  EXPECT_EQ(provenance.inputs, std::vector<std::string>{c2d_});
  EXPECT_NE(provenance.command_line.find("mc-triangulate " + c2d_ + " -o " + out),
            std::string::npos)
      << provenance.command_line;
  ASSERT_EQ(provenance.history.size(), 1u);
  EXPECT_EQ(provenance.history[0].rfind("mc-synth ", 0), 0u) << provenance.history[0];

  // Every ray names a centroid of an ok camera-frame, at most once.
  int64_t points = 0;
  for (int64_t f = 0; f < m3d.num_frames(); ++f) {
    std::set<std::pair<int, int>> used;
    for (int64_t p = m3d.Points(f).begin; p < m3d.Points(f).end; ++p, ++points) {
      EXPECT_GE(m3d.Rays(p).size(), 2);
      EXPECT_TRUE(std::isfinite(m3d.residual_px[p]));
      for (int64_t r = m3d.Rays(p).begin; r < m3d.Rays(p).end; ++r) {
        const int camera = m3d.ray_camera[r];
        EXPECT_EQ(c2d.Status(f, camera), FrameStatus::kOk);
        EXPECT_LT(m3d.ray_centroid[r], c2d.Indices(f, camera).size());
        EXPECT_TRUE(used.emplace(camera, m3d.ray_centroid[r]).second);
      }
    }
  }
  EXPECT_GT(points, 2000);

  // mc-eval finds the truth through the provenance.
  const test::CommandResult eval =
      test::RunCommand(test::ToolPath("mc-eval") + " -q --json " + out);
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_NE(eval.out.find("\"kind\": \"points\""), std::string::npos) << eval.out;
  EXPECT_NE(eval.out.find("\"missed\": 0,"), std::string::npos) << eval.out;
}

TEST_F(TriangulateToolTest, ReadsNoTruth) {
  const std::string copy = File("copy.c2d.h5");
  CopyWithoutTruth(c2d_, copy);
  ASSERT_FALSE(ReadTruth(copy).has_value());
  const std::string a = File("with_truth.m3d.h5"), b = File("without_truth.m3d.h5");
  ASSERT_EQ(Triangulate("-q " + c2d_ + " -o " + a).exit_code, 0);
  ASSERT_EQ(Triangulate("-q " + copy + " -o " + b).exit_code, 0);
  ExpectSamePoints(ReadPointsFile(a), ReadPointsFile(b));
}

TEST_F(TriangulateToolTest, ThreadsDoNotChangeThePoints) {
  const std::string a = File("one.m3d.h5"), b = File("two.m3d.h5");
  ASSERT_EQ(Triangulate("-q --threads 1 " + c2d_ + " -o " + a).exit_code, 0);
  ASSERT_EQ(Triangulate("-q --threads 3 " + c2d_ + " -o " + b).exit_code, 0);
  ExpectSamePoints(ReadPointsFile(a), ReadPointsFile(b));
}

TEST_F(TriangulateToolTest, CalibWinsAndIsCarriedForward) {
  // The same rig with a shifted origin: points move with it.
  const std::string calib = EditedCalibration("shifted.yaml", [](Calibration* c) {
    for (Camera& camera : c->cameras) camera.world_from_camera.translation.x() += 0.5;
    c->volume_min.x() += 0.5;
    c->volume_max.x() += 0.5;
  });
  const std::string plain = File("plain.m3d.h5"), shifted = File("shifted.m3d.h5");
  ASSERT_EQ(Triangulate("-q " + c2d_ + " -o " + plain).exit_code, 0);
  const test::CommandResult r =
      Triangulate("-q " + c2d_ + " -o " + shifted + " --calibration " + calib);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointsData a = ReadPointsFile(plain), b = ReadPointsFile(shifted);
  std::ifstream file(calib);
  std::stringstream text;
  text << file.rdbuf();
  EXPECT_EQ(b.trial.calibration_yaml, text.str());
  EXPECT_EQ(ReadProvenance(shifted).inputs, (std::vector<std::string>{c2d_, calib}));
  ASSERT_EQ(a.num_points(), b.num_points());
  for (int64_t i = 0; i < a.num_points(); ++i) {
    EXPECT_LT((b.position[i] - a.position[i] - Eigen::Vector3d(0.5, 0, 0)).norm(), 1e-9);
  }
}

TEST_F(TriangulateToolTest, VolumeOptionBoundsThePoints) {
  const std::string out = File("half.m3d.h5");
  // The half of the volume with x < 0.
  ASSERT_EQ(Triangulate("-q " + c2d_ + " -o " + out + " --volume -1.5,-1.5,0,0,1.5,2").exit_code,
            0);
  const PointsData half = ReadPointsFile(out);
  for (const Eigen::Vector3d& x : half.position) EXPECT_LE(x.x(), 0.0);
  // The points of the other half are counted per frame, and the warning the
  // log gave is in the provenance.
  ASSERT_EQ(static_cast<int64_t>(half.outside_volume.size()), half.num_frames());
  int64_t dropped = 0;
  for (int32_t n : half.outside_volume) dropped += n;
  EXPECT_GT(dropped, half.num_points() / 4);
  const std::vector<std::string> notes = ReadProvenance(out).notes;
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("warning: " + std::to_string(dropped) + " points lay outside"),
            std::string::npos)
      << notes[0];
  ASSERT_EQ(Triangulate("-q " + c2d_ + " -o " + File("open.m3d.h5") + " --volume none").exit_code,
            0);
  EXPECT_GT(ReadPointsFile(File("open.m3d.h5")).num_points(), half.num_points());
}

TEST_F(TriangulateToolTest, ACameraWhoseCalibrationIsOffIsWarnedAbout) {
  // Camera 6 moved by 3 mm: ~0.5 px of error on its rays, ten times the noise.
  const std::string calib = EditedCalibration("off.yaml", [](Calibration* c) {
    c->cameras[6].world_from_camera.translation += Eigen::Vector3d(0.003, 0, 0);
  });
  const test::CommandResult r =
      Triangulate(c2d_ + " -o " + File("off.m3d.h5") + " --calibration " + calib);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("camera cam07: reprojection noise"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("camera cam01: reprojection noise"), std::string::npos) << r.err;
  EXPECT_GT(ReadPointsFile(File("off.m3d.h5")).num_points(), 2000);
}

TEST_F(TriangulateToolTest, ACameraTheCalibrationLacksIsAnError) {
  const std::string calib =
      EditedCalibration("renamed.yaml", [](Calibration* c) { c->cameras[2].id = "camXX"; });
  const test::CommandResult r =
      Triangulate(c2d_ + " -o " + File("x.m3d.h5") + " --calibration " + calib);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/camera_ids: camera 'cam03' is not in the calibration " + calib),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("--calibration"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(File("x.m3d.h5")));
}

TEST_F(TriangulateToolTest, AnImageSizeMismatchIsAnError) {
  const std::string calib =
      EditedCalibration("size.yaml", [](Calibration* c) { c->cameras[0].width = 1280; });
  const test::CommandResult r =
      Triangulate(c2d_ + " -o " + File("x.m3d.h5") + " --calibration " + calib);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/image_size: camera 'cam01' has 1024x1024 px images but the calibration"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("1280x1024"), std::string::npos) << r.err;
}

TEST_F(TriangulateToolTest, ACameraFacingAwayFromTheVolumeIsAnError) {
  const std::string calib = EditedCalibration("away.yaml", [](Calibration* c) {
    // Turned by 180 degrees about its y axis: it looks away from the volume.
    Rigid3d& pose = c->cameras[4].world_from_camera;
    pose.rotation =
        pose.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()));
  });
  const test::CommandResult r =
      Triangulate(c2d_ + " -o " + File("x.m3d.h5") + " --calibration " + calib);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(calib + ": camera 'cam05': the whole capture volume"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("lies behind the camera"), std::string::npos) << r.err;
}

TEST_F(TriangulateToolTest, NaNInTheCalibrationIsAnError) {
  std::string text = CalibrationToYaml(
      ReadCalibrationFile((test::SourceDir() / "models" / "studio10.yaml").string()));
  const size_t at = text.find("fx: ");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, text.find(',', at) - at, "fx: .nan");
  const std::string calib = File("nan.yaml");
  test::WriteTextFile(calib, text);
  const test::CommandResult r =
      Triangulate(c2d_ + " -o " + File("x.m3d.h5") + " --calibration " + calib);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(calib + ": line "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("fx"), std::string::npos) << r.err;
}

TEST_F(TriangulateToolTest, ACentroidsFileWithoutCalibrationNeedsCalib) {
  CentroidsData c2d = ReadCentroidsFile(c2d_);
  c2d.trial.calibration_yaml.clear();
  const std::string bare = File("bare.c2d.h5");
  WriteCentroidsFile(bare, c2d, ReadProvenance(c2d_));
  test::CommandResult r = Triangulate(bare + " -o " + File("x.m3d.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(bare + ": /calibration: the file carries no calibration"), std::string::npos)
      << r.err;
  r = Triangulate("-q " + bare + " -o " + File("bare.m3d.h5") + " --calibration " +
                  (test::SourceDir() / "models" / "studio10.yaml").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(ReadPointsFile(File("bare.m3d.h5")).trial.calibration_yaml.empty());
}

TEST_F(TriangulateToolTest, UsageErrorsExitWithTwo) {
  const std::string out = " -o " + File("u.m3d.h5");
  for (const std::string& args :
       {c2d_ + out + " --min-cameras 1", c2d_ + out + " --volume 1,2,3",
        c2d_ + out + " --volume 0,0,0,1,1,-1", c2d_ + out + " --volume 0,0,x,1,1,1",
        c2d_ + out + " --ray-tolerance-mm 0", c2d_ + out + " --max-residual-px -1",
        c2d_ + out + " --max-residual-mm 9", c2d_ + out + " --outlier-sigmas -1",
        c2d_ + out + " --search fast", c2d_, c2d_ + " -o " + c2d_, out.substr(1)}) {
    const test::CommandResult r = Triangulate(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_FALSE(r.err.empty()) << args;
  }
  EXPECT_FALSE(std::filesystem::exists(File("u.m3d.h5")));
  EXPECT_EQ(ReadCentroidsFile(c2d_).num_frames(), 60);  // the input is untouched
}

// mc-triangulate links libhdf5 statically (CMakeLists.txt, MC_STATIC_HDF5):
// a filter plugin, which links the shared libhdf5, must never be loaded into
// it, even from HDF5_PLUGIN_PATH; a file that needs one is refused with a
// message that says which filter and how to rewrite the file.
TEST_F(TriangulateToolTest, AFilterThatNeedsAPluginIsRefusedNotLoaded) {
  const std::string lz4 = File("lz4.c2d.h5");
  std::filesystem::copy_file(c2d_, lz4, std::filesystem::copy_options::overwrite_existing);
  // An array mc-triangulate reads (it reads no flags).
  test::StoreThroughFilter(lz4, "/centroids/radius", h5::kLz4FilterId);
  if (H5Zfilter_avail(h5::kLz4FilterId) > 0) {
    // This test links the shared libhdf5, which loads the plugin: the file is sound.
    const CentroidsData read = ReadCentroidsFile(lz4), original = ReadCentroidsFile(c2d_);
    ASSERT_EQ(read.centroids.size(), original.centroids.size());
    for (size_t i = 0; i < read.centroids.size(); ++i) {
      EXPECT_EQ(read.centroids[i].radius, original.centroids[i].radius) << i;
    }
  }
  const std::string out = File("lz4.m3d.h5");
  const test::CommandResult r =
      test::RunCommand("HDF5_PLUGIN_PATH=/usr/lib/x86_64-linux-gnu/hdf5/serial/plugins " +
                       test::ToolPath("mc-triangulate") + " " + lz4 + " -o " + out);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(lz4 + ": /centroids/radius: is compressed with HDF5 filter 32004 ('lz4')"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("loads no filter plugins"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("h5repack -f SHUF -f GZIP=4 " + lz4), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(TriangulateToolTest, AMissingInputIsAnError) {
  const test::CommandResult r = Triangulate(File("nothing.c2d.h5") + " -o " + File("x.m3d.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nothing.c2d.h5"), std::string::npos) << r.err;
}

TEST_F(TriangulateToolTest, HelpAndVersion) {
  test::CommandResult r = Triangulate("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* option : {"--calibration", "--min-cameras", "--max-residual-px",
                             "--max-residual-mm", "--ray-tolerance-mm", "--outlier-sigmas",
                             "--volume", "--search", "--threads", "-q", "-v"}) {
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
  }
  r = Triangulate("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, std::string("mc-triangulate ") + kVersion + "\n");
}

}  // namespace
}  // namespace mc
