// mc-record end to end over real GVCP/GVSP: Aravis GigE Vision fake cameras
// on loopback addresses serve an mc-synth trial's rendered frames, one image
// per software trigger; mc-record records them; the recording is compared
// image by image with what was served, and run through mc-centroid and
// mc-triangulate against the synthetic truth (mc-eval). Also: a camera that
// dies mid-capture, SIGKILL / SIGTERM of the recorder, a size-limited file,
// cameras that do not exist.

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "formats/hdf5/lz4_chunk.h"
#include "formats/stage/frames_file.h"
#include "tests/e2e/record/fake_camera_bed.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tools/mc-record/chunk_encoding.h"

namespace mc {
namespace {

constexpr int kFrames = 30;  // the synthetic trial's frames (1 s at 30 Hz)
// Recording rate: low enough for a loaded 2-core CI machine (cameras, recorder
// and other tests share it); bench/record measures the real throughput.
constexpr double kRateHz = 10;
const std::vector<std::string> kIds = {"cam01", "cam02", "cam03", "cam04"};

class RecordE2e : public ::testing::Test {
 protected:
  // Each test uses its own addresses: ctest may run the tests side by side.
  void Start(int first_octet) {
    first_octet_ = first_octet;
    if (!test::CanAddLoopbackAddresses()) {
      GTEST_SKIP() << "needs root and iproute2 to add 127.0.0.x addresses for fake cameras";
    }
    rig_ = dir_.File("rig.yaml");
    synth_ = dir_.File("synth.frames.h5");
    test::WriteSmallRig(rig_);
    const test::CommandResult synth = test::RunCommand(
        test::ToolPath("mc-synth") + " -q --rig " + rig_ + " --rate-hz 30 --duration-s 1 " +
        "--centroid-noise-px 0 --frames-out " + synth_);
    ASSERT_EQ(synth.exit_code, 0) << synth.err;
    addresses_ = std::make_unique<test::LoopbackAddresses>(first_octet, 4);
    config_ = dir_.File("studio.yaml");
    test::WriteTextFile(config_,
                        test::RecordConfigYaml(kIds, addresses_->addresses(), rig_, kRateHz));
  }

  // One mc-fake-cameras process serving `ids` (extra arguments appended).
  std::unique_ptr<test::ChildProcess> Serve(const std::vector<int>& cameras,
                                            const std::vector<std::string>& extra = {}) {
    // Serials unique to this test (tests may run side by side).
    std::vector<std::string> argv = {test::ToolPath("mc-fake-cameras"), synth_, "--serial-prefix",
                                     "t" + std::to_string(first_octet_)};
    for (int c : cameras) {
      argv.insert(argv.end(), {"--camera", kIds[c], "--address", addresses_->addresses()[c]});
    }
    argv.insert(argv.end(), extra.begin(), extra.end());
    const std::string name = "fake" + std::to_string(servers_++);
    auto server = std::make_unique<test::ChildProcess>(argv, dir_.File(name + ".out"),
                                                       dir_.File(name + ".err"));
    const size_t expected = cameras.size();
    EXPECT_TRUE(server->WaitFor(
        [&](const std::string& out, const std::string&) {
          return test::CountLines(out) >= static_cast<int>(expected);
        },
        20))
        << "fake cameras did not come up: " << server->err();
    return server;
  }

  std::vector<std::unique_ptr<test::ChildProcess>> ServeEachAlone(
      const std::vector<std::vector<std::string>>& extra) {
    std::vector<std::unique_ptr<test::ChildProcess>> servers;
    for (int c = 0; c < 4; ++c) servers.push_back(Serve({c}, extra[c]));
    return servers;
  }

  std::string Record(const std::string& output) const {
    return test::ToolPath("mc-record") + " --config " + config_ + " -o " + output;
  }

  // Recorded image `frame` of every camera whose status is ok equals the
  // image served for it: the synthetic frame (frame_index mod kFrames), with
  // the pixels under `sparse` zeroed (mc-record --sparse).
  void ExpectServedImages(const FramesReader& recorded, int64_t* ok_camera_frames = nullptr,
                          int sparse = 0) {
    FramesReader served = FramesReader::Open(synth_);
    std::vector<uint8_t> a(512 * 512), b(512 * 512);
    int64_t ok = 0;
    for (int64_t t = 0; t < recorded.num_frames(); ++t) {
      for (int c = 0; c < recorded.num_cameras(); ++c) {
        if (recorded.status(t, c) != FrameStatus::kOk) continue;
        ASSERT_EQ(recorded.ReadImage(t, c, a.data()), ImageReadStatus::kOk);
        served.ReadImage(recorded.frame_index(t) % kFrames, served.CameraIndex(kIds[c]), b.data());
        ASSERT_EQ(recorded.sparse_threshold(c), sparse);
        ZeroPixelsBelow(b.data(), b.size(), 1, sparse);
        ASSERT_TRUE(a == b) << kIds[c] << " frame " << t << " (frame_index "
                            << recorded.frame_index(t) << ") is not the image served for it";
        ++ok;
      }
    }
    if (ok_camera_frames != nullptr) *ok_camera_frames = ok;
  }

  test::TempDir dir_;
  std::string rig_, synth_, config_;
  std::unique_ptr<test::LoopbackAddresses> addresses_;
  int servers_ = 0;
  int first_octet_ = 0;
};

TEST_F(RecordE2e, FourCamerasRecordEveryFrameInSyncAndReproduceTheTruth) {
  Start(71);
  if (IsSkipped()) return;
  auto server = Serve({0, 1, 2, 3});

  const test::CommandResult list = test::RunCommand(test::ToolPath("mc-record") + " --list");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  for (int c = 0; c < 4; ++c) {
    EXPECT_CONTAINS(list.out, "Aravis-Fake-t71" + kIds[c]);
    EXPECT_CONTAINS(list.out, addresses_->addresses()[c]);
  }

  const std::string trial = dir_.File("trial.frames.h5");
  const test::CommandResult record =
      test::RunCommand(Record(trial) + " --frame-count " + std::to_string(kFrames));
  ASSERT_EQ(record.exit_code, 0) << record.err;
  EXPECT_CONTAINS(record.err, "30 frames from 4 cameras");

  FramesReader recorded = FramesReader::Open(trial);
  EXPECT_TRUE(recorded.complete());
  ASSERT_EQ(recorded.num_frames(), kFrames);
  ASSERT_EQ(recorded.num_cameras(), 4);
  EXPECT_DOUBLE_EQ(recorded.trial().frame_rate_hz, kRateHz);
  EXPECT_FALSE(recorded.trial().calibration_yaml.empty());
  for (int64_t t = 0; t < kFrames; ++t) {
    EXPECT_EQ(recorded.frame_index(t), t);
    for (int c = 0; c < 4; ++c) {
      ASSERT_EQ(recorded.status(t, c), FrameStatus::kOk) << kIds[c] << " frame " << t;
      EXPECT_GT(recorded.host_timestamp_ns(t, c), 0);
      EXPECT_GT(recorded.device_timestamp_ns(t, c), 0);
    }
  }
  // Lossless and in sync: every camera's frame t is exactly the trial's frame t.
  int64_t ok = 0;
  ExpectServedImages(recorded, &ok);
  EXPECT_EQ(ok, 4 * kFrames);

  // Down the pipeline. Of all visible marker views, the share with a centroid
  // within 0.05 px of the truth (the rest are markers merged or cut in the
  // 512 x 512 images: 98.3 % here); the same numbers as mc-centroid gives on
  // the rendered file itself (the recording is lossless).
  const std::string c2d = dir_.File("trial.c2d.h5"), m3d = dir_.File("trial.m3d.h5");
  const std::string direct = dir_.File("direct.c2d.h5");
  for (const auto& [in, out] : {std::pair{trial, c2d}, std::pair{synth_, direct}}) {
    const test::CommandResult centroid =
        test::RunCommand(test::ToolPath("mc-centroid") + " -q " + in + " -o " + out);
    ASSERT_EQ(centroid.exit_code, 0) << centroid.err;
  }
  const auto eval = [&](const std::string& file, const std::string& gate) {
    const test::CommandResult result = test::RunCommand(test::ToolPath("mc-eval") + " -q --json " +
                                                        gate + " " + file + " --truth " + synth_);
    EXPECT_EQ(result.exit_code, 0) << result.err;
    return result.out;
  };
  const std::string within = eval(c2d, "--gate-px 0.05");
  EXPECT_GT(test::JsonNumber(within, "detection_rate"), 0.975) << within;
  EXPECT_LE(test::JsonNumber(within, "max_px"), 0.05) << within;
  const std::string all = eval(c2d, "");
  EXPECT_GT(test::JsonNumber(all, "detection_rate"), 0.99) << all;
  EXPECT_EQ(test::JsonNumber(all, "missing_camera_frames"), 0) << all;
  const std::string reference = eval(direct, "");
  EXPECT_EQ(test::JsonNumber(all, "rms_px"), test::JsonNumber(reference, "rms_px"));
  EXPECT_EQ(test::JsonNumber(all, "matched"), test::JsonNumber(reference, "matched"));
  // And in 3D (mc-triangulate with the calibration mc-record copied in).
  const test::CommandResult triangulate =
      test::RunCommand(test::ToolPath("mc-triangulate") + " -q " + c2d + " -o " + m3d);
  ASSERT_EQ(triangulate.exit_code, 0) << triangulate.err;
  const std::string points = eval(m3d, "");
  EXPECT_LT(test::JsonNumber(points, "rms_mm"), 1.0) << points;
  EXPECT_LT(test::JsonNumber(points, "missed_rate"), 0.04) << points;
  EXPECT_LT(test::JsonNumber(points, "ghost_rate"), 0.01) << points;
}

TEST_F(RecordE2e, ACameraKilledMidCaptureIsMissingFromThenOnAndTheOthersKeepRecording) {
  Start(75);
  if (IsSkipped()) return;
  // cam03's process kills itself (SIGKILL) after serving 10 images. Recorded
  // LZ4-compressed with the pixels under 20 zeroed (read back through the
  // HDF5 LZ4 plugin).
  auto servers = ServeEachAlone({{}, {}, {"--kill-after", "10"}, {}});
  const std::string trial = dir_.File("trial.frames.h5");
  const test::CommandResult record =
      test::RunCommand(Record(trial) + " --frame-count " + std::to_string(kFrames) +
                       " --camera-timeout-s 1 --compression lz4 --sparse 20");
  EXPECT_EQ(record.exit_code, 3) << record.err;
  EXPECT_CONTAINS(record.err, "cam03");
  EXPECT_CONTAINS(record.err, "MISSING");
  EXPECT_CONTAINS(record.err, "LOST");

  FramesReader recorded = FramesReader::Open(trial);
  EXPECT_TRUE(recorded.complete());
  ASSERT_EQ(recorded.num_frames(), kFrames);
  const int lost = recorded.CameraIndex("cam03");
  for (int64_t t = 0; t < kFrames; ++t) {
    for (int c = 0; c < 4; ++c) {
      if (c == lost) continue;
      EXPECT_EQ(recorded.status(t, c), FrameStatus::kOk) << kIds[c] << " frame " << t;
    }
    // Its first 10 images arrived; none after the 10th.
    EXPECT_EQ(recorded.status(t, lost), t < 10 ? FrameStatus::kOk : FrameStatus::kMissing)
        << "cam03 frame " << t;
  }
  ExpectServedImages(recorded, nullptr, 20);
  // Dark marker images with the noise under 20 zeroed shrink far.
  EXPECT_LT(std::filesystem::file_size(trial), uintmax_t{kFrames} * 4 * 512 * 512 / 20);
}

TEST_F(RecordE2e, SigkillLeavesAFileReadableUpToTheLastFlushAndSigtermStopsCleanly) {
  Start(79);
  if (IsSkipped()) return;
  auto server = Serve({0, 1, 2, 3});
  const std::string trial = dir_.File("killed.frames.h5");
  int64_t flushed = 0;
  {
    test::ChildProcess recorder({test::ToolPath("mc-record"), "-v", "--config", config_, "-o",
                                 trial, "--duration-s", "60", "--flush-interval-s", "0.2"},
                                dir_.File("rec.out"), dir_.File("rec.err"));
    ASSERT_TRUE(recorder.WaitFor(
        [&](const std::string&, const std::string& err) {
          const size_t at = err.rfind("flushed ");
          if (at == std::string::npos) return false;
          flushed = std::atoll(err.c_str() + at + 8);
          return flushed >= 10;
        },
        30))
        << recorder.err();
    recorder.Signal(SIGKILL);
    EXPECT_EQ(recorder.Wait(), 128 + SIGKILL);
  }
  EXPECT_FALSE(std::filesystem::exists(trial));
  const std::vector<std::string> leftovers = FindUnfinishedFramesFiles(trial);
  ASSERT_EQ(leftovers.size(), 1u);
  {
    FramesReader leftover = FramesReader::Open(leftovers[0]);
    EXPECT_FALSE(leftover.complete());
    EXPECT_GE(leftover.num_frames(), flushed);
    ExpectServedImages(leftover);
  }
  const test::CommandResult recover =
      test::RunCommand(test::ToolPath("mc-record") + " --recover " + leftovers[0] + " -o " + trial);
  ASSERT_EQ(recover.exit_code, 0) << recover.err;
  EXPECT_GE(FramesReader::Open(trial).num_frames(), flushed);

  // A fresh server: the fake cameras count their images from their start.
  server.reset();
  server = Serve({0, 1, 2, 3});
  const std::string stopped = dir_.File("stopped.frames.h5");
  test::ChildProcess recorder({test::ToolPath("mc-record"), "-v", "--config", config_, "-o",
                               stopped, "--duration-s", "60", "--flush-interval-s", "0.2"},
                              dir_.File("rec2.out"), dir_.File("rec2.err"));
  // A few frames written first (the first flush may come with the first
  // frame, 0.25 s after the start).
  ASSERT_TRUE(recorder.WaitFor(
      [](const std::string&, const std::string& err) {
        const size_t at = err.rfind("flushed ");
        return at != std::string::npos && std::atoll(err.c_str() + at + 8) >= 3;
      },
      30))
      << recorder.err();
  recorder.Signal(SIGTERM);
  // Every frame up to where the first camera's thread saw the stop, complete
  // for every camera (the last one too: it used to be written before the
  // end was known, with the cameras that had already stopped missing).
  const int status = recorder.Wait();
  ASSERT_EQ(status, 0) << recorder.err();
  EXPECT_CONTAINS(recorder.err(), "stopped by SIGTERM");
  FramesReader complete = FramesReader::Open(stopped);
  EXPECT_TRUE(complete.complete());
  ASSERT_GT(complete.num_frames(), 1);
  for (int64_t t = 0; t < complete.num_frames(); ++t) {
    for (int c = 0; c < 4; ++c) {
      EXPECT_EQ(complete.status(t, c), FrameStatus::kOk) << kIds[c] << " frame " << t;
    }
  }
  ExpectServedImages(complete);
  EXPECT_TRUE(FindUnfinishedFramesFiles(stopped).empty());
}

TEST_F(RecordE2e, AFullDiskIsAClearErrorAndLeavesTheFramesUpToTheLastFlush) {
  Start(83);
  if (IsSkipped()) return;
  // A 12 MiB tmpfs: ~11 frames of 4 x 256 KiB; flushed every 0.1 s (every frame).
  const std::string disk = dir_.File("disk");
  std::filesystem::create_directory(disk);
  const test::CommandResult mount = test::RunCommand("mount -t tmpfs -o size=12m tmpfs " + disk);
  if (mount.exit_code != 0) GTEST_SKIP() << "cannot mount a tmpfs: " << mount.err;
  struct Unmount {
    std::string path;
    ~Unmount() { test::RunCommand("umount " + path); }
  } unmount{disk};
  auto server = Serve({0, 1, 2, 3});
  const std::string trial = disk + "/full.frames.h5";
  const test::CommandResult record =
      test::RunCommand(Record(trial) + " --frame-count 300 --flush-interval-s 0.1");
  EXPECT_EQ(record.exit_code, 1) << record.err;
  EXPECT_CONTAINS(record.err, "writing failed");
  EXPECT_CONTAINS(record.err, "No space left on device");
  EXPECT_CONTAINS(record.err, "mc-record --recover");
  EXPECT_FALSE(std::filesystem::exists(trial));
  const std::vector<std::string> leftovers = FindUnfinishedFramesFiles(trial);
  ASSERT_EQ(leftovers.size(), 1u) << record.err;
  EXPECT_CONTAINS(record.err, leftovers[0]);
  {
    FramesReader leftover = FramesReader::Open(leftovers[0]);
    EXPECT_FALSE(leftover.complete());
    EXPECT_GE(leftover.num_frames(), 1);
    EXPECT_LT(leftover.num_frames(), 12);
    ExpectServedImages(leftover);
  }
  std::filesystem::remove(leftovers[0]);

  // A file size limit (RLIMIT_FSIZE, 6 MiB): SIGXFSZ is ignored, the write
  // fails with EFBIG, and the recorder neither dies of the signal nor crashes
  // at exit (HDF5's exit handler once segfaulted on the file it could not close).
  server.reset();  // a fresh server counts its images from frame 0 again
  server = Serve({0, 1, 2, 3});
  const std::string limited = dir_.File("limited.frames.h5");
  const test::CommandResult capped =
      test::RunCommand("bash -c 'ulimit -f 6144; exec " + Record(limited) +
                       " --frame-count 300 --flush-interval-s 0.1'");
  EXPECT_EQ(capped.exit_code, 1) << capped.err;
  EXPECT_CONTAINS(capped.err, "writing failed");
  EXPECT_CONTAINS(capped.err, "File too large");
  EXPECT_CONTAINS(capped.err, "raise the file size limit");
  EXPECT_FALSE(std::filesystem::exists(limited));
  const std::vector<std::string> kept = FindUnfinishedFramesFiles(limited);
  ASSERT_EQ(kept.size(), 1u) << capped.err;
  FramesReader leftover = FramesReader::Open(kept[0]);
  EXPECT_FALSE(leftover.complete());
  EXPECT_GE(leftover.num_frames(), 1);
  EXPECT_LT(leftover.num_frames(), 6);
  ExpectServedImages(leftover);
}

TEST_F(RecordE2e, ACameraThatIsNotThereIsAClearErrorNamingTheConfigLine) {
  Start(87);
  if (IsSkipped()) return;
  auto server = Serve({0, 1, 2});  // cam04 is not served
  const std::string trial = dir_.File("none.frames.h5");
  const test::CommandResult record =
      test::RunCommand(Record(trial) + " --frame-count " + std::to_string(kFrames));
  EXPECT_EQ(record.exit_code, 1) << record.err;
  EXPECT_CONTAINS(record.err, config_);
  EXPECT_CONTAINS(record.err, "camera 'cam04'");
  EXPECT_CONTAINS(record.err, "no camera with address '" + addresses_->addresses()[3] + "'");
  EXPECT_CONTAINS(record.err, "line 14");
  EXPECT_FALSE(std::filesystem::exists(trial));
  EXPECT_TRUE(FindUnfinishedFramesFiles(trial).empty());
}

}  // namespace
}  // namespace mc
