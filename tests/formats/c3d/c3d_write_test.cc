// The C3D writer: the header and parameter section checked field by field
// against the C3D specification, and the round trip through the reader.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>

#include "formats/c3d/c3d.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

int U16(const std::vector<uint8_t>& b, size_t at) { return b[at] | b[at + 1] << 8; }
float F32(const std::vector<uint8_t>& b, size_t at) {
  return std::bit_cast<float>(uint32_t{b[at]} | uint32_t{b[at + 1]} << 8 |
                              uint32_t{b[at + 2]} << 16 | uint32_t{b[at + 3]} << 24);
}

C3dWriteData Sample(int markers, int frames) {
  C3dWriteData data;
  for (int i = 0; i < markers; ++i) data.labels.push_back("M" + std::to_string(i + 1));
  data.num_frames = frames;
  data.frame_rate_hz = 120;
  data.first_frame = 5;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  for (int k = 0; k < frames * markers * 3; ++k) data.position_m.push_back(u(rng));
  for (int a = 0; a < 3; ++a) data.position_m[(2 * markers + 1) * 3 + a] = std::nan("");
  return data;
}

TEST(C3dWrite, HeaderAndParameterSectionFollowTheSpecification) {
  const C3dWriteData data = Sample(300, 20);
  const std::vector<uint8_t> b = C3dBytes(data);
  // Header, block 1 (words are 1-based in the specification).
  EXPECT_EQ(b[0], kC3dParameterBlock);  // word 1, byte 1: the parameter section's block
  EXPECT_EQ(b[1], 0x50);                // word 1, byte 2: the C3D key
  EXPECT_EQ(U16(b, 2), 300);            // word 2: points
  EXPECT_EQ(U16(b, 4), 0);              // word 3: analog values per frame
  EXPECT_EQ(U16(b, 6), 5);              // word 4: first frame
  EXPECT_EQ(U16(b, 8), 24);             // word 5: last frame
  EXPECT_EQ(F32(b, 12), -1.0f);         // words 7-8: scale, negative = float storage
  const int data_start = U16(b, 16);    // word 9: the data's first block
  EXPECT_EQ(U16(b, 18), 0);             // word 10: analog samples per frame
  EXPECT_EQ(F32(b, 20), 120.0f);        // words 11-12: frame rate
  // Parameter section header: byte 3 its block count, byte 4 the processor.
  const size_t p = 512;
  EXPECT_EQ(b[p + 1], 0x50);
  const int blocks = b[p + 2];
  EXPECT_EQ(b[p + 3], 84) << "Intel";
  EXPECT_EQ(data_start, kC3dParameterBlock + blocks);
  // The first record is the POINT group: name length, negative id, name, offset.
  EXPECT_EQ(b[p + 4], 5);
  EXPECT_EQ(static_cast<int8_t>(b[p + 5]), -1);
  EXPECT_EQ(std::string(b.begin() + p + 6, b.begin() + p + 11), "POINT");
  EXPECT_EQ(U16(b, p + 11), 2 + 1 + 20) << "offset to the next record: itself, length, text";
  // Data: frames * points * 4 floats, padded to whole blocks.
  const size_t data_bytes = 20 * 300 * 16;
  EXPECT_EQ(b.size(), (data_start - 1) * 512 + (data_bytes + 511) / 512 * 512);
  EXPECT_EQ(b.size() % 512, 0u);

  const C3dFile f = ParseC3d(b, "written.c3d");
  EXPECT_TRUE(f.warnings.empty()) << f.warnings.front();
  EXPECT_EQ(f.processor, C3dProcessor::kIntel);
  EXPECT_TRUE(f.float_storage);
  EXPECT_EQ(f.scale, -1.0);
  EXPECT_EQ(f.header_data_start, data_start);
  EXPECT_EQ(f.data_start, data_start);
  EXPECT_EQ(f.first_frame, 5);
  EXPECT_EQ(f.last_frame, 24);
  EXPECT_EQ(f.units, "mm");
  EXPECT_EQ(f.Find("POINT", "USED")->ints, std::vector<int>{300});
  EXPECT_EQ(f.Find("POINT", "FRAMES")->ints, std::vector<int>{20});
  EXPECT_EQ(f.Find("POINT", "DATA_START")->ints, std::vector<int>{data_start});
  EXPECT_EQ(f.Find("POINT", "RATE")->floats, std::vector<float>{120});
  EXPECT_EQ(f.Find("POINT", "SCALE")->floats, std::vector<float>{-1});
  EXPECT_EQ(f.Find("POINT", "LABELS")->dims, (std::vector<int>{4, 255}));
  EXPECT_EQ(f.Find("POINT", "LABELS2")->dims, (std::vector<int>{4, 45}));
  EXPECT_EQ(f.Find("ANALOG", "USED")->ints, std::vector<int>{0});
  EXPECT_EQ(f.Find("TRIAL", "ACTUAL_START_FIELD")->ints, (std::vector<int>{5, 0}));
  EXPECT_EQ(f.Find("TRIAL", "ACTUAL_END_FIELD")->ints, (std::vector<int>{24, 0}));
  EXPECT_EQ(f.labels, data.labels);
}

TEST(C3dWrite, RoundTripReproducesTheFloatValues) {
  const C3dWriteData data = Sample(7, 40);
  test::TempDir dir;
  const std::string path = dir.File("x.c3d");
  WriteC3dFile(path, data);
  const C3dFile f = ReadC3dFile(path);
  ASSERT_EQ(f.num_frames, 40);
  ASSERT_EQ(f.num_points, 7);
  EXPECT_DOUBLE_EQ(f.frame_rate_hz, 120);
  for (size_t k = 0; k < data.position_m.size(); ++k) {
    if (std::isnan(data.position_m[k])) {
      ASSERT_TRUE(std::isnan(f.position[k])) << k;
      continue;
    }
    // Stored as float millimetres: the float comes back bit for bit.
    ASSERT_EQ(f.position[k], static_cast<double>(static_cast<float>(data.position_m[k] * 1000)));
  }
  EXPECT_EQ(f.residual[2 * 7 + 1], -1.0f);
  EXPECT_EQ(f.residual[0], 0.0f);
}

}  // namespace
}  // namespace mc
