// The stage files are readable outside this code: h5py (Debian's, under
// /usr/bin/python3) reads a centroids file and a frames file written here and
// gets the same numbers, following the recipes in formats/SPEC.md.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "formats/stage/centroids_file.h"
#include "formats/stage/frames_file.h"
#include "tests/formats/stage/stage_test_data.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

constexpr const char* kPython = "/usr/bin/python3";

bool HaveH5py() {
  return test::RunCommand(std::string(kPython) + " -c 'import h5py, numpy'").exit_code == 0;
}

// Runs `script` with the file as argv[1]; returns its lines as key -> words.
std::map<std::string, std::vector<std::string>> RunPython(const test::TempDir& dir,
                                                          const std::string& script,
                                                          const std::string& file) {
  std::string script_path = dir.File("read.py");
  test::WriteTextFile(script_path, script);
  test::CommandResult result =
      test::RunCommand(std::string(kPython) + " " + script_path + " " + file);
  EXPECT_EQ(result.exit_code, 0) << result.err;
  std::map<std::string, std::vector<std::string>> lines;
  std::istringstream in(result.out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string key, word;
    words >> key;
    while (words >> word) lines[key].push_back(word);
  }
  return lines;
}

std::string Hex(const std::string& text) {
  std::string hex;
  char buffer[3];
  for (unsigned char c : text) {
    std::snprintf(buffer, sizeof(buffer), "%02x", c);
    hex += buffer;
  }
  return hex;
}

constexpr const char* kCentroidsScript = R"(import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], 'r')
print('format', f.attrs['format'], type(f.attrs['format']).__name__)
print('format_version', f.attrs['format_version'])
print('inputs', *list(f.attrs['inputs']), *[type(s).__name__ for s in f.attrs['inputs']])
print('frame_rate_hz', repr(float(f.attrs['frame_rate_hz'])))
print('frame_index', *[int(v) for v in f['frame_index'][:]])
print('camera_ids', *f['camera_ids'].asstr()[:])
print('calibration', f['calibration'].asstr()[()].encode().hex())
print('image_size', *f['image_size'].shape, *f['image_size'][:].ravel())
off = f['centroids/offsets'][:]
print('offsets', *off)
for name in ['x', 'y', 'area', 'peak', 'sum_intensity', 'radius', 'roundness']:
    d = f['centroids/' + name]
    print(name, d.dtype, *[repr(float(v)) for v in d[:]])
print('flags', f['centroids/flags'].dtype, *f['centroids/flags'][:])
print('status', *f['centroids/status'].shape, *f['centroids/status'][:].ravel())
C = len(f['camera_ids'])
row = 2 * C + 1
print('x_frame2_camera1', *[repr(float(v)) for v in f['centroids/x'][off[row]:off[row + 1]]])
)";

TEST(H5py, ReadsACentroidsFileWithTheSameNumbers) {
  if (!HaveH5py()) GTEST_SKIP() << kPython << " has no h5py (apt-get install python3-h5py)";
  test::TempDir dir;
  std::string path = dir.File("trial.c2d.h5");
  CentroidsData data = test::SampleCentroids();
  Provenance provenance = test::SampleProvenance("mc-centroid");
  WriteCentroidsFile(path, data, provenance);
  auto lines = RunPython(dir, kCentroidsScript, path);

  EXPECT_EQ(lines["format"], (std::vector<std::string>{"mc.centroids", "str"}));
  EXPECT_EQ(lines["format_version"], std::vector<std::string>{"1.0"});
  EXPECT_EQ(lines["inputs"], (std::vector<std::string>{"in.h5", "calibration.yaml", "str", "str"}));
  EXPECT_EQ(lines["frame_rate_hz"], std::vector<std::string>{"120.0"});
  std::vector<std::string> frame_index;
  for (int64_t f : data.trial.frame_index) frame_index.push_back(std::to_string(f));
  EXPECT_EQ(lines["frame_index"], frame_index);
  EXPECT_EQ(lines["camera_ids"], data.camera_ids);
  EXPECT_EQ(lines["calibration"], std::vector<std::string>{Hex(data.trial.calibration_yaml)});
  std::vector<std::string> sizes = {"3", "2"};
  for (const auto& size : data.image_sizes) {
    sizes.push_back(std::to_string(size[0]));
    sizes.push_back(std::to_string(size[1]));
  }
  EXPECT_EQ(lines["image_size"], sizes);
  std::vector<std::string> offsets;
  for (int64_t o : data.offsets) offsets.push_back(std::to_string(o));
  EXPECT_EQ(lines["offsets"], offsets);

  auto check_floats = [&](const std::string& name, float Centroid::*member) {
    const std::vector<std::string>& words = lines[name];
    ASSERT_EQ(words.size(), data.centroids.size() + 1) << name;
    EXPECT_EQ(words[0], "float32") << name;
    for (size_t i = 0; i < data.centroids.size(); ++i) {
      EXPECT_EQ(std::strtod(words[i + 1].c_str(), nullptr),
                static_cast<double>(data.centroids[i].*member))
          << name << "[" << i << "]";
    }
  };
  check_floats("x", &Centroid::x);
  check_floats("y", &Centroid::y);
  check_floats("area", &Centroid::area);
  check_floats("peak", &Centroid::peak);
  check_floats("sum_intensity", &Centroid::sum_intensity);
  check_floats("radius", &Centroid::radius);
  check_floats("roundness", &Centroid::roundness);
  std::vector<std::string> flags = {"uint32"};
  for (const Centroid& c : data.centroids) flags.push_back(std::to_string(c.flags));
  EXPECT_EQ(lines["flags"], flags);
  std::vector<std::string> status = {"5", "3"};
  for (uint8_t s : data.status) status.push_back(std::to_string(s));
  EXPECT_EQ(lines["status"], status);
  std::vector<double> x_range;
  for (const std::string& word : lines["x_frame2_camera1"])
    x_range.push_back(std::strtod(word.c_str(), nullptr));
  std::vector<double> expected;
  for (const Centroid& c : data.Range(2, 1)) expected.push_back(c.x);
  EXPECT_EQ(x_range, expected);
  EXPECT_FALSE(expected.empty());
}

constexpr const char* kFramesScript = R"(import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], 'r')
for cam in f['camera_ids'].asstr()[:]:
    images = f['cameras/' + cam + '/images']
    print(cam + '_shape', images.dtype, *images.shape, images.compression)
    for t in range(images.shape[0]):
        v = images[t].astype(np.int64).ravel()
        print(cam + '_' + str(t), int(v.sum()), int((v * np.arange(v.size)).sum()))
    print(cam + '_status', *f['cameras/' + cam + '/status'][:])
)";

TEST(H5py, ReadsImagesWrittenAsDirectChunks) {
  if (!HaveH5py()) GTEST_SKIP() << kPython << " has no h5py (apt-get install python3-h5py)";
  test::TempDir dir;
  std::string path = dir.File("trial.frames.h5");
  std::vector<FrameCameraInfo> cameras = {{"cam01", 32, 24, 8}, {"cam02", 20, 10, 16}};
  TrialInfo trial;
  trial.frame_rate_hz = 30;
  FramesWriter writer =
      FramesWriter::Create(path, cameras, trial, test::SampleProvenance("mc-synth"));
  std::mt19937 random(5);
  std::vector<std::vector<std::vector<int64_t>>> pixels(2);  // [camera][frame] values
  for (int t = 0; t < 4; ++t) {
    std::vector<std::vector<uint8_t>> bytes(2);
    std::vector<CameraFrame> frames(2);
    for (int c = 0; c < 2; ++c) {
      std::vector<int64_t> values(cameras[c].width * cameras[c].height, 0);
      for (size_t i = 0; i < values.size(); ++i) {
        // Frame 2 is noise (stored raw, filter skipped); the others dark with spots.
        if (t == 2 || random() % 17 == 0) values[i] = random() % (c == 0 ? 256 : 65536);
      }
      bytes[c].resize(cameras[c].image_bytes());
      for (size_t i = 0; i < values.size(); ++i) {
        if (c == 0) {
          bytes[c][i] = static_cast<uint8_t>(values[i]);
        } else {
          uint16_t value = static_cast<uint16_t>(values[i]);
          std::memcpy(&bytes[c][2 * i], &value, 2);
        }
      }
      bool missing = t == 1 && c == 1;
      frames[c].status = missing ? FrameStatus::kMissing : FrameStatus::kOk;
      frames[c].pixels = missing ? nullptr : bytes[c].data();
      if (missing) values.assign(values.size(), 0);
      pixels[c].push_back(values);
    }
    writer.WriteFrame(t, frames);
  }
  writer.Close();
  auto lines = RunPython(dir, kFramesScript, path);
  EXPECT_EQ(lines["cam01_shape"], (std::vector<std::string>{"uint8", "4", "24", "32", "gzip"}));
  EXPECT_EQ(lines["cam02_shape"], (std::vector<std::string>{"uint16", "4", "10", "20", "gzip"}));
  for (int c = 0; c < 2; ++c) {
    for (int t = 0; t < 4; ++t) {
      int64_t sum = 0, weighted = 0;
      for (size_t i = 0; i < pixels[c][t].size(); ++i) {
        sum += pixels[c][t][i];
        weighted += pixels[c][t][i] * static_cast<int64_t>(i);
      }
      EXPECT_EQ(lines[cameras[c].id + "_" + std::to_string(t)],
                (std::vector<std::string>{std::to_string(sum), std::to_string(weighted)}))
          << cameras[c].id << " frame " << t;
    }
  }
  EXPECT_EQ(lines["cam02_status"], (std::vector<std::string>{"0", "1", "0", "0"}));
}

}  // namespace
}  // namespace mc
