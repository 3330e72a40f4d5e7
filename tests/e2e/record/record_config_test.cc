// The studio file of mc-record: strict reading, errors with the file and line.

#include "tools/mc-record/record_config.h"

#include <gtest/gtest.h>

#include "tests/support/expect_error.h"

namespace mc {
namespace {

const char* kStudio = R"(format: mc.record
format_version: 1
frame_rate_hz: 60
trigger: software
calibration: rig.yaml
buffers: 40
camera_defaults: {exposure_us: 500, packet_size: 8192}
cameras:
  - id: cam01
    device: Aravis-Fake-cam01
  - id: cam02
    serial: GV02
    gain: 3
    roi: [8, 16, 320, 240]
  - id: cam03
    address: 127.0.0.4
    pixel_format: Mono16
    exposure_us: 700
)";

TEST(RecordConfig, ReadsEveryKeyAndAppliesTheDefaults) {
  const RecordConfig config = ParseRecordConfig(kStudio, "studio.yaml", "/studio");
  EXPECT_DOUBLE_EQ(config.frame_rate_hz, 60);
  EXPECT_EQ(config.trigger, TriggerMode::kSoftware);
  EXPECT_EQ(config.calibration_path, "/studio/rig.yaml");
  EXPECT_EQ(config.EffectiveBuffers(), 40);
  ASSERT_EQ(config.cameras.size(), 3u);
  EXPECT_EQ(config.cameras[0].key, DeviceKey::kDeviceId);
  EXPECT_EQ(config.cameras[0].device, "Aravis-Fake-cam01");
  EXPECT_EQ(config.cameras[0].settings.exposure_us, 500);
  EXPECT_EQ(config.cameras[0].settings.packet_size, 8192);
  EXPECT_EQ(config.cameras[0].line, 9);
  EXPECT_EQ(config.cameras[1].key, DeviceKey::kSerial);
  EXPECT_EQ(config.cameras[1].settings.gain, 3);
  EXPECT_EQ(config.cameras[1].settings.roi_x, 8);
  EXPECT_EQ(config.cameras[1].settings.roi_height, 240);
  EXPECT_EQ(config.cameras[2].key, DeviceKey::kAddress);
  EXPECT_EQ(config.cameras[2].settings.pixel_format, "Mono16");
  EXPECT_EQ(config.cameras[2].settings.exposure_us, 700);
}

struct BadCase {
  const char* find;
  const char* replace;
  int line;
  const char* says;
};

TEST(RecordConfig, MistakesNameTheFileTheLineAndTheFix) {
  const std::vector<BadCase> cases = {
      {"    gain: 3", "    gian: 3", 13, "gian"},                   // unknown key, with a hint
      {"trigger: software", "trigger: sometimes", 4, "sometimes"},  // unknown trigger
      {"    serial: GV02\n", "", 11, "names no device"},
      {"    address: 127.0.0.4", "    address: 127.0.0.400", 16, "not an IPv4 address"},
      {"  - id: cam02", "  - id: cam01", 11, "duplicate camera id"},
      {"pixel_format: Mono16", "pixel_format: RGB8", 17, "RGB8"},
      {"roi: [8, 16, 320, 240]", "roi: [8, 16, 0, 240]", 14, "roi"},
      {"frame_rate_hz: 60", "frame_rate_hz: -1", 3, "frame_rate_hz"},
      {"format: mc.record", "format: mc.calibration", 1, "mc.record"},
      {"    device: Aravis-Fake-cam01", "    device: x\n    serial: y", 11, "more than one"},
  };
  for (const BadCase& bad : cases) {
    std::string text = kStudio;
    const size_t at = text.find(bad.find);
    ASSERT_NE(at, std::string::npos) << bad.find;
    text.replace(at, std::string(bad.find).size(), bad.replace);
    const InputError error =
        test::ExpectInputError([&] { ParseRecordConfig(text, "studio.yaml", ""); });
    EXPECT_EQ(error.file(), "studio.yaml") << bad.find;
    EXPECT_CONTAINS(error.what(), "line " + std::to_string(bad.line));
    EXPECT_CONTAINS(error.what(), bad.says);
    EXPECT_FALSE(error.remedy().empty()) << error.what();
  }
}

TEST(RecordConfig, CompressionAndSparseAreReadAndCheckedWhenGiven) {
  EXPECT_FALSE(ParseRecordConfig(kStudio, "s.yaml", "").compression.has_value());
  EXPECT_FALSE(ParseRecordConfig(kStudio, "s.yaml", "").sparse_threshold.has_value());
  const auto with = [](const std::string& lines) {
    std::string text = kStudio;
    text.replace(text.find("buffers: 40"), 11, "buffers: 40\n" + lines);
    return text;
  };
  const RecordConfig config = ParseRecordConfig(with("compression: lz4\nsparse: 12"), "s.yaml", "");
  EXPECT_EQ(config.compression, FrameCompression::kLz4);
  EXPECT_EQ(config.sparse_threshold, 12);
  InputError error =
      test::ExpectInputError([&] { ParseRecordConfig(with("compression: zstd"), "s.yaml", ""); });
  EXPECT_CONTAINS(error.what(), "line 7");
  EXPECT_CONTAINS(error.what(), "zstd");
  EXPECT_CONTAINS(error.remedy(), "lz4");
  error = test::ExpectInputError([&] { ParseRecordConfig(with("sparse: 70000"), "s.yaml", ""); });
  EXPECT_CONTAINS(error.what(), "line 7");
  EXPECT_CONTAINS(error.what(), "sparse");
}

TEST(RecordConfig, AnUnknownTopLevelKeyIsRejectedWithTheNearestValidOne) {
  std::string text = kStudio;
  text.replace(text.find("buffers: 40"), 11, "bufers: 40");
  const InputError error = test::ExpectInputError([&] { ParseRecordConfig(text, "s.yaml", ""); });
  EXPECT_CONTAINS(error.what(), "line 6");
  EXPECT_CONTAINS(error.what(), "bufers");
  EXPECT_CONTAINS(error.what(), "buffers");
}

}  // namespace
}  // namespace mc
